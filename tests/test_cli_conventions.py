"""Command-line conventions: KEY=VALUE overrides, ``gridnoise config``, ``--version``,
``-v``/``-q`` anywhere, the dashboard link, third-party chatter silenced."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
import yaml

from gridnoise import __version__
from gridnoise.cli import main
from gridnoise.config import parse_config

TINY = textwrap.dedent("""\
    name: tiny
    seed: 7
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1], placements: 2}
    simulation: false
    """)


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


def _run(capsys, config, store, *args):
    rc = main(["run", str(config), "-o", str(store), "--workers", "1", "--no-progress", *args])
    return rc, capsys.readouterr()


def test_overrides_reach_the_workers_are_recorded_and_resume(tiny, tmp_path, capsys):
    """noise.sigma=0.1 doubles σ: the theory variance (σ² G1²) is four times the file's, so
    the workers ran the effective config; the store records it and its overrides, a rerun
    with the same overrides resumes, and one that changes nothing result-shaping
    (sources.candidates=all, the default) resumes too."""
    base, over = tmp_path / "base.zarr", tmp_path / "over.zarr"
    assert _run(capsys, tiny, base)[0] == 0
    rc, out = _run(capsys, tiny, over, "noise.sigma=0.1", "noise.tau0=[0.5, 2.0]")
    assert rc == 0
    a, b = xr.open_zarr(base), xr.open_zarr(over)
    assert b.tau0.values.tolist() == [0.5, 2.0]
    ratio = b.theory_variance.sel(tau0=0.5) / a.theory_variance.sel(tau0=0.5)
    np.testing.assert_allclose(ratio.values, 4.0, rtol=1e-9)
    assert json.loads(b.attrs["overrides"]) == ["noise.sigma=0.1", "noise.tau0=[0.5, 2.0]"]
    effective = parse_config(b.attrs["config"])
    assert effective.noise.sigma == 0.1 and effective.noise.tau0 == [0.5, 2.0]
    assert json.loads(a.attrs["overrides"]) == [] and a.attrs["config"] == TINY
    # same effective config: nothing to compute
    rc, out = _run(
        capsys, tiny, over, "noise.tau0=[0.5, 2.0]", "noise.sigma=0.1", "sources.candidates=all"
    )
    assert rc == 0 and "0 computed, 4 already done" in out.out
    rc, out = _run(capsys, tiny, over, "noise.sigma=0.2", "noise.tau0=[0.5, 2.0]")
    assert rc == 2 and "holds a sweep of another config (noise.sigma: 0.1 -> 0.2)" in out.err


@pytest.mark.parametrize(
    "override, message",
    [
        ("noise.tau=[1]", "noise.tau: unknown key"),
        ("sources.placements=0", "sources.placements: Input should be greater than or equal to 1"),
        (
            "simulation.dt=0.01",
            "override simulation.dt: simulation is a value (False), not a mapping",
        ),
        ("inertia.3.m=2", "override inertia.3.m: inertia has 1 entries"),
        ("noise.sigma", "override 'noise.sigma': expected KEY=VALUE"),
        ("seed.x=1", "override seed.x: seed is a value (7), not a mapping"),
        ("noise.tau0=[1,", "override noise.tau0: value '[1,' is not valid YAML"),
    ],
)
def test_a_bad_override_is_one_line_exit_2_and_writes_nothing(
    tiny, tmp_path, capsys, override, message
):
    rc, out = _run(capsys, tiny, tmp_path / "x.zarr", override)
    assert rc == 2
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gridnoise: error: ")
    assert message in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.yaml"]


def test_a_key_given_twice_is_refused_with_overrides_too(tmp_path, capsys):
    """Overrides read the file with the same duplicate-key check as a plain run."""
    cfg = tmp_path / "twice.yaml"
    cfg.write_text(TINY + "seed: 8\n")
    rc, out = _run(capsys, cfg, tmp_path / "x.zarr", "noise.sigma=0.1")
    (line,) = out.err.strip().splitlines()
    assert rc == 2 and "seed: key given twice (first on line 2)" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["twice.yaml"]


def test_config_prints_the_effective_validated_config(tiny, capsys):
    """Overrides before and after options; list indices; the output parses back to the
    same config, with every default filled in."""
    assert main(["config", str(tiny), "inertia.0.m=2", "-q", "noise.tau0=[1,2]"]) == 0
    out = capsys.readouterr().out
    data = yaml.safe_load(out)
    assert data["inertia"][0]["m"] == 2 and data["noise"]["tau0"] == [1.0, 2.0]
    assert data["sources"]["candidates"] == "all" and data["simulation"] is False
    expected = parse_config(TINY.replace("m: 1.0", "m: 2").replace("tau0: [0.5]", "tau0: [1, 2]"))
    assert parse_config(out) == expected


def test_version_and_verbosity_before_or_after_the_subcommand(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"gridnoise {__version__}"
    from gridnoise.cli import _parse_args

    assert _parse_args(["-v", "grids", "-v"]).verbosity == 2
    assert _parse_args(["grids", "-vv"]).verbosity == 2
    assert _parse_args(["grids", "-q"]).verbosity == -1
    assert _parse_args(["-q", "grid", "case118"]).verbosity == -1
    assert _parse_args(["grid", "case118"]).verbosity == 0


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "gridnoise", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_run_shows_the_dashboard_link_and_no_third_party_chatter(tiny, tmp_path):
    """Default verbosity: the dashboard link and nothing from pandapower or dask; -v adds
    gridnoise's own progress, still without pandapower's plotly notice, which -vv shows;
    -q drops the link."""
    p = _cli("run", str(tiny), "-o", "a.zarr", "--workers", "1", "--no-progress", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "gridnoise: dask dashboard: http://" in p.stderr
    assert p.stderr.strip().count("\n") == 0, p.stderr  # that one line only
    p = _cli("grid", "case118", "-v", cwd=tmp_path)
    assert p.returncode == 0
    assert "INFO gridnoise.grids._load: loaded case118" in p.stderr
    assert "plotly" not in p.stderr and "pandapower" not in p.stderr
    p = _cli("-v", "grid", "case118", "-v", cwd=tmp_path)  # -vv: third parties speak
    assert p.returncode == 0 and "pandapower" in p.stderr
    p = _cli(
        "-q", "run", str(tiny), "-o", "b.zarr", "--workers", "1", "--no-progress", cwd=tmp_path
    )
    assert p.returncode == 0 and p.stderr == "", p.stderr


def test_overrides_doctest():
    import doctest

    import gridnoise.overrides

    result = doctest.testmod(gridnoise.overrides)
    assert result.attempted > 0 and result.failed == 0
