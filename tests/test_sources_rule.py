"""Random placements: ``candidates: loads`` are the buses with load (not a zero-injection
busbar), a placement repeats no earlier one where the candidates allow, the repeats left
are one warning line, and a store begun under the earlier rule resumes with its own draws."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import xarray as xr

from gridnoise.cli import main
from gridnoise.jobs import prepare_sweep, store_attributes

DATA = Path(__file__).parent / "data"

#: case6_balanced with bus 7, a busbar without load or generation, hung off bus 6.
BUSBAR_CASE = (
    (DATA / "case6_balanced.m")
    .read_text()
    .replace("case6_balanced", "case7_busbar")
    .replace(
        "\t6\t1\t70\t10\t0\t0\t1\t1\t0\t230\t1\t1.1\t0.9;\n",
        "\t6\t1\t70\t10\t0\t0\t1\t1\t0\t230\t1\t1.1\t0.9;\n"
        "\t7\t1\t0\t0\t0\t0\t1\t1\t0\t230\t1\t1.1\t0.9;\n",
    )
    .replace(
        "\t5\t6\t0.01\t0.30\t0\t0\t0\t0\t0\t0\t1\t-360\t360;\n",
        "\t5\t6\t0.01\t0.30\t0\t0\t0\t0\t0\t0\t1\t-360\t360;\n"
        "\t6\t7\t0.01\t0.10\t0\t0\t0\t0\t0\t0\t1\t-360\t360;\n",
    )
)
LOAD_BUSES = {3, 4, 5, 6}  # bus 3 has a generator and a load; 1 and 2 generators only

CONFIG = textwrap.dedent("""\
    name: loads
    seed: 5
    grid: {file: case7_busbar.m}
    inertia: [{profile: homogeneous, m: 1.0, d: 0.5}]
    noise: {model: levy, sigma: 0.05, skewness: 0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1], placements: 4, candidates: loads}
    simulation: false
    """)


def _config(tmp_path: Path, text: str = CONFIG) -> Path:
    assert "case7_busbar" in BUSBAR_CASE and "\t7\t1\t0" in BUSBAR_CASE
    (tmp_path / "case7_busbar.m").write_text(BUSBAR_CASE)
    path = tmp_path / "loads.yaml"
    path.write_text(text)
    return path


def _run(config: Path, store: Path, *extra: str) -> int:
    return main(["run", str(config), "-o", str(store), "--workers", "1", "--no-progress", *extra])


def _source_sets(store: Path) -> list[tuple[int, ...]]:
    ds = xr.open_zarr(store)
    is_source = ds["is_source"].isel(n_sources=0).transpose("placement", "node").values
    return [tuple(ds.node.values[row].tolist()) for row in is_source]


def test_loads_are_the_buses_with_load_each_drawn_once_when_placements_allow(tmp_path, caplog):
    config = _config(tmp_path)
    assert _run(config, tmp_path / "s.zarr") == 0
    sets = _source_sets(tmp_path / "s.zarr")
    # four placements of one source among the four buses with load: each bus once, and
    # never the busbar 7 nor the generator-only buses 1, 2
    assert sorted(sets) == [(b,) for b in sorted(LOAD_BUSES)]
    assert "repeat" not in caplog.text
    attrs = xr.open_zarr(tmp_path / "s.zarr").attrs
    assert json.loads(attrs["source_candidate_buses"]) == sorted(LOAD_BUSES)
    assert attrs["source_placement_rule"] == 2


def test_more_placements_than_source_sets_warn_in_one_line_how_many_repeat(tmp_path, caplog):
    config = _config(tmp_path, CONFIG.replace("placements: 4", "placements: 6"))
    assert _run(config, tmp_path / "s.zarr") == 0
    lines = [r.getMessage() for r in caplog.records if "repeat" in r.getMessage()]
    assert len(lines) == 1
    assert "sources.placements: 2 random placements repeat an earlier source set" in lines[0]
    assert sorted(set(_source_sets(tmp_path / "s.zarr"))) == [(b,) for b in sorted(LOAD_BUSES)]


def test_more_sources_than_buses_with_load_is_one_line(tmp_path, capsys):
    config = _config(tmp_path, CONFIG.replace("n_sources: [1]", "n_sources: [5]"))
    assert _run(config, tmp_path / "s.zarr") == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "gridnoise: error: sources.n_sources: 5 exceeds the 4 buses with load of "
        "case7_busbar (candidates: loads)"
    )
    assert not (tmp_path / "s.zarr").exists()


def _old_store(config: Path, store: Path) -> None:
    """A store as gridnoise wrote it before the placement rule: its draws (buses without
    generation, repeats allowed) and no ``source_placement_rule`` attribute."""
    from gridnoise.jobs import fingerprint, kind_for
    from sweep import run_sweep

    prepared = prepare_sweep(config, placement_rule=1)
    attrs = store_attributes(prepared)
    del attrs["source_placement_rule"]
    run_sweep(
        prepared.space,
        prepared.job_fn,
        store,
        prepared.template,
        attrs=attrs,
        fingerprint=fingerprint(prepared.cfg),
        depends_on=kind_for(prepared.cfg).store_depends_on(prepared.cfg, prepared.template),
        workers=1,
    )


def test_a_store_begun_under_the_earlier_rule_resumes_with_its_own_draws(tmp_path, capsys, caplog):
    config = _config(tmp_path, CONFIG.replace("placements: 4", "placements: 3"))
    old = tmp_path / "old.zarr"
    _old_store(config, old)
    before = _source_sets(old)
    assert set(before) <= {(4,), (5,), (6,), (7,)}  # the old candidates: no generation
    assert _run(config, tmp_path / "new.zarr") == 0
    assert _source_sets(tmp_path / "new.zarr") != before  # the new rule draws otherwise
    capsys.readouterr()
    assert _run(config, old) == 0  # resumed, not refused as another sweep
    out = capsys.readouterr()
    assert "0 computed, 3 already done" in out.out
    assert "begun under placement rule 1" in caplog.text
    assert "resuming with its own placements" in caplog.text
    assert _source_sets(old) == before
    assert "source_placement_rule" not in xr.open_zarr(old).attrs
    assert np.all(xr.open_zarr(old)["done"].values)
