"""Renewable candidate buses: read from pandapower's ``sgen`` and a file's ``mpc.genfuel``,
carried through merging and Kron reduction, counted by ``gridnoise grid``, refused on a
grid without any, and recorded in a store's attributes."""

from __future__ import annotations

import json
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from gridnoise.cli import main
from gridnoise.grids import kron_reduce_grid, load_grid, load_raw, merge_buses, prepare

DATA = Path(__file__).parent / "data"
GENFUEL = DATA / "case6_genfuel.m"


def _sgen_bus_numbers(loader: str) -> set[int]:
    """Bus numbers of the in-service static generators, read from pandapower directly."""
    import pandapower.networks as pn

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        net = getattr(pn, loader)()
    sg = net.sgen[net.sgen.in_service.astype(bool)]
    names = net.bus.loc[sg.bus.values, "name"]
    try:
        return {int(v) for v in names}
    except (TypeError, ValueError):
        return {int(v) for v in sg.bus.values}


def test_renewable_buses_of_a_shipped_case_are_its_static_generators(shipped_grid):
    grid = shipped_grid("case300")
    expected = _sgen_bus_numbers("case300")
    assert len(expected) == 8
    assert set(grid.bus_numbers[grid.is_renewable].tolist()) == expected
    assert set(grid.bus_numbers[grid.candidate_buses("renewables")].tolist()) == expected


def test_a_grid_without_static_generators_has_no_renewable_buses(shipped_grid):
    assert not shipped_grid("case118").is_renewable.any()


def test_genfuel_marks_the_in_service_wind_and_solar_generators_of_a_case_file():
    grid = load_grid(GENFUEL)
    # bus 2 wind, bus 3 solar; bus 1 coal; bus 5's wind unit is out of service
    assert grid.bus_numbers[grid.is_renewable].tolist() == [2, 3]
    assert not load_grid(DATA / "case6_balanced.m").is_renewable.any()  # no genfuel


def test_a_genfuel_of_the_wrong_length_is_an_error_naming_the_file(tmp_path):
    from gridnoise.grids import GridError

    bad = tmp_path / "short.m"
    bad.write_text(GENFUEL.read_text().replace("\t'wind';\n};", "};"))
    with pytest.raises(GridError, match=r"short\.m.*mpc\.genfuel has 3 entries, mpc\.gen 4 rows"):
        load_grid(bad)


def test_renewable_flags_follow_their_bus_numbers_through_kron_reduction():
    raw, branches = load_raw("case300")
    flagged = set(raw.bus_numbers[raw.is_renewable].tolist())
    grid = prepare(raw, branches)
    # eliminate every zero-injection bus, renewable ones included where they inject nothing
    zero = np.flatnonzero((np.abs(grid.power) < 1e-12) & ~grid.is_generator)
    extra = grid.index_of(sorted(flagged))[:2]  # two renewable buses eliminated by force
    reduced = kron_reduce_grid(grid, np.union1d(zero, extra), "test")
    kept = set(reduced.bus_numbers[reduced.is_renewable].tolist())
    eliminated = set(reduced.metadata["kron_eliminated_renewable_buses"])
    assert eliminated == set(grid.bus_numbers[extra].tolist()) | (
        flagged & set(grid.bus_numbers[zero].tolist())
    )
    assert kept == flagged - eliminated
    assert kept and len(reduced.bus_numbers) < grid.n_buses


def test_a_bus_merge_keeps_a_renewable_flag_of_any_merged_bus():
    raw, branches = load_raw("case300")
    threshold = 0.01
    merged, _ = merge_buses(raw, branches, threshold)
    groups = merged.metadata["merged_buses"]
    flagged = set(raw.bus_numbers[raw.is_renewable].tolist())
    # one merged group has its renewable bus behind a representative without one
    assert any(flagged & set(v) and int(k) not in flagged for k, v in groups.items())
    for number, flag in zip(merged.bus_numbers, merged.is_renewable, strict=True):
        members = groups.get(int(number), [int(number)])
        assert flag == bool(flagged & set(members)), number


def test_gridnoise_grid_prints_the_candidate_counts(capsys):
    assert main(["grid", str(GENFUEL)]) == 0
    out = capsys.readouterr().out
    # loads: the buses with load, 3 (beside a generator) to 6
    assert "candidates  generators 3, loads 4, renewables 2 (sources.candidates)" in out


_CONFIG = textwrap.dedent("""\
    name: renewables-test
    seed: 3
    grid: {GRID}
    inertia: {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: 0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [2], placements: 3, candidates: renewables}
    simulation: false
    """)


def test_renewable_candidates_on_a_grid_without_any_is_one_line_exit_2(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(_CONFIG.replace("{GRID}", "{case: case118}"))
    out = tmp_path / "out.zarr"
    assert main(["run", str(cfg), "-o", str(out), "--workers", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "gridnoise: error: sources.candidates: grid 'case118' has no renewable buses (no "
        "static generators, no mpc.genfuel wind/solar/pv/wave/tidal generator); choose "
        "candidates: all, generators or loads"
    ]
    assert not out.exists()


def test_sources_at_renewable_candidates_are_drawn_among_them_and_recorded(tmp_path):
    from gridnoise.jobs import prepare_sweep, store_attributes

    cfg = tmp_path / "c.yaml"
    cfg.write_text(_CONFIG.replace("{GRID}", "{file: " + str(GENFUEL) + "}"))
    sweep = prepare_sweep(cfg)
    attrs = store_attributes(sweep)
    assert attrs["source_candidates"] == "renewables"
    assert attrs["source_candidate_count"] == 2
    assert json.loads(attrs["source_candidate_buses"]) == [2, 3]
    grid = sweep.ctx.grid
    placed = [set(job.params["placement"]) for job in sweep.space.jobs()]
    assert len(placed) == 3
    assert all(set(grid.bus_numbers[sorted(s)].tolist()) == {2, 3} for s in placed)
