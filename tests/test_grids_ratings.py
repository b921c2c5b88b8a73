"""Branch ratings (MATPOWER RATE_A, MVA) and case orientations carried through preparation."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from gridnoise.grids import kron_reduce_grid, load_grid, ring
from gridnoise.grids._pandapower import grid_from_net, net_from_case, net_from_matpower_file

DATA = Path(__file__).parent / "data"
RATED = DATA / "case5_rated.m"


def by_pair(grid):
    return {
        (int(a), int(b)): r
        for a, b, r in zip(grid.from_bus, grid.to_bus, grid.rating_mva, strict=True)
    }


def test_file_ratings_are_summed_over_parallel_branches_and_nan_where_unlimited():
    g = load_grid(RATED)
    got = by_pair(g)
    assert got.keys() == {(1, 2), (5, 1), (2, 3), (3, 4), (4, 5)}
    assert got[(1, 2)] == 250.0  # 100 + 150, the second listed 2 -> 1
    assert got[(5, 1)] == 75.5
    assert got[(3, 4)] == 80.0
    assert np.isnan(got[(2, 3)])  # one of the pair is unlimited (RATE_A = 0)
    assert np.isnan(got[(4, 5)])


def test_orientation_is_the_files_even_where_pandapower_turns_a_transformer():
    net, _ = net_from_matpower_file(RATED)
    assert set(net.trafo.hv_bus) == {3}  # pandapower stores the 3 -> 4 transformer as 4 -> 3
    g = load_grid(RATED)
    assert (3, 4) in by_pair(g) and (5, 1) in by_pair(g)
    np.testing.assert_array_equal(g.lines[:, 0], g.index_of(g.from_bus))
    reversed_rows = np.flatnonzero(g.reversed_edges)
    np.testing.assert_array_equal(g.lines[reversed_rows], g.edges[reversed_rows, ::-1])


def test_pandapower_round_trip_returns_the_files_rate_a():
    """Without the file's table, pandapower's RATE_A (max_i_ka, sn_mva) gives the same MVA."""
    net, _ = net_from_matpower_file(RATED)
    raw, branches = grid_from_net(net, "rated", {})
    file_grid, _ = grid_from_net(net, "rated", {}, net_from_matpower_file(RATED)[1])
    np.testing.assert_array_equal(raw.edges, file_grid.edges)
    np.testing.assert_allclose(raw.rating_mva, file_grid.rating_mva, rtol=1e-12)
    assert branches["rate"].shape == branches["x"].shape


def test_unrated_test_cases_have_nan_ratings():
    for name in ("case5_traps.m", "case6_balanced.m"):
        g = load_grid(DATA / name)
        assert g.rating_mva.shape == (g.n_branches,) and np.all(np.isnan(g.rating_mva))


def test_case118_carries_its_rate_a_and_line_orientation():
    g = load_grid("case118")
    assert np.all(np.isfinite(g.rating_mva))
    # case118's RATE_A is 9900 MVA on every branch; parallel circuits add up
    np.testing.assert_allclose(g.rating_mva / 9900.0, np.round(g.rating_mva / 9900.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        net = net_from_case("case118")
    case = {
        (int(net.bus.name[f]), int(net.bus.name[t]))
        for f, t in zip(net.line.from_bus, net.line.to_bus, strict=True)
    }
    case |= {
        (int(net.bus.name[f]), int(net.bus.name[t]))
        for f, t in zip(net.trafo.hv_bus, net.trafo.lv_bus, strict=True)
    }
    ours = set(by_pair(g))
    assert ours <= case and len(ours) == g.n_branches


def test_pegase1354_ratings_nan_where_the_case_has_none():
    g = load_grid("pegase1354")
    rated = np.isfinite(g.rating_mva)
    assert 0 < rated.sum() < g.n_branches
    assert np.all(g.rating_mva[rated] > 0) and np.all(g.rating_mva[rated] < 1e5)
    assert g.metadata["n_rated_branches"] >= rated.sum()


def test_kron_made_or_changed_branches_lose_their_rating():
    g = load_grid(RATED)
    reduced = kron_reduce_grid(g, g.index_of([4]), "test")
    got = by_pair(reduced)
    assert (1, 2) in got and got[(1, 2)] == 250.0  # untouched
    assert np.isnan(got[(3, 5)])  # made by the reduction
    assert reduced.metadata["kron_unrated_branches"] == 1  # 3 -> 4 (80 MVA) is gone
    g300 = load_grid("case300")
    assert g300.metadata["kron_unrated_branches"] >= 1


def test_grids_without_ratings_default_to_nan_and_their_edge_order():
    g = ring(6)
    assert np.all(np.isnan(g.rating_mva)) and not g.reversed_edges.any()
    np.testing.assert_array_equal(g.lines, g.edges)


def test_merged_buses_sum_the_ratings_of_branches_made_parallel():
    g = load_grid(RATED, merge_below=0.15)  # merges 1-2 (x = 0.10) and 4-5 (x = 0.10)
    got = by_pair(g)
    # 2 -> 3 (120) and 2 -> 3 (unlimited) become 1 -> 3: NaN; 5 -> 1 (75.5) becomes 4 -> 1
    assert set(got) == {(1, 3), (3, 4), (4, 1)}
    assert got[(4, 1)] == 75.5
    assert np.isnan(got[(1, 3)])
    assert pytest.approx(80.0) == got[(3, 4)]
