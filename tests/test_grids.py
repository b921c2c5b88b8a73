"""Grid models: the MATPOWER DC-model traps, on real shipped cases and a small file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gridnoise.grids import CATALOG, GridError, load_grid, load_raw, random_geometric, ring
from gridnoise.network import count_negative_eigenvalues, extreme_eigenvalues, laplacian

DATA = Path(__file__).parent / "data"
ALL = list(CATALOG)


def test_file_case_traps_match_hand_computed_dc_model():
    """b = 1/(x·tap) with tap 0 meaning 1, parallel branches summed, out-of-service dropped,
    shunt conductance and phase shifter as injections (MATPOWER's makeBdc)."""
    g, _ = load_raw(DATA / "case5_traps.m")
    assert g.bus_numbers.tolist() == [10, 20, 30, 40, 50]
    b = dict(zip(map(tuple, g.edges.tolist()), g.susceptance, strict=True))
    assert b == pytest.approx(
        {
            (0, 1): 1 / 0.1 + 1 / 0.2,
            (1, 2): 1 / (0.25 * 1.05),
            (2, 3): 1 / 0.2,
            (3, 4): 1 / 0.1,
            (0, 4): 1 / 0.3,
        }
    )
    shift = np.deg2rad(3.0) * 10.0  # b·shift of branch 40-50
    expected = np.array([1.0, -0.6, 0.6 - 0.4, -0.5 - 0.05 + shift, -0.3 - shift])
    np.testing.assert_allclose(g.power, expected, atol=1e-12)
    assert g.metadata["n_phase_shifters"] == 1


def test_balanced_file_keeps_every_generators_dispatch_slack_included():
    """case6_balanced: PG 100 (slack) + 70 + 110 MW = load 280 MW. By hand, on 100 MVA:
    P = (PG - PD)/100 = [1.0, 0.7, 0.9, -1.0, -0.9, -0.7] pu, nothing to balance."""
    raw, _ = load_raw(DATA / "case6_balanced.m")
    g = load_grid(DATA / "case6_balanced.m")
    expected = [1.0, 0.7, 0.9, -1.0, -0.9, -0.7]
    np.testing.assert_allclose(raw.power, expected, atol=1e-12)
    np.testing.assert_allclose(g.power, expected, atol=1e-12)
    assert abs(g.metadata["balanced_mismatch_pu"]) < 1e-12
    assert g.metadata["generation_mw"] == pytest.approx(280.0)
    assert g.metadata["demand_mw"] == pytest.approx(280.0)


def test_file_mismatch_is_the_true_one_and_spread_by_rating(tmp_path):
    """case6_balanced with 20 MW more load at bus 6 and a second, out-of-service 50 MW unit
    at bus 2: generation 280 MW, load 300 MW, mismatch -0.2 pu, spread over PMAX
    200:150:150 → +0.08, +0.06, +0.06 pu."""
    text = (DATA / "case6_balanced.m").read_text()
    text = text.replace("\t6\t1\t70\t10\t", "\t6\t1\t90\t10\t").replace(
        "\t3\t110\t0\t300\t-300\t1\t100\t1\t150\t0;\n",
        "\t3\t110\t0\t300\t-300\t1\t100\t1\t150\t0;\n\t2\t50\t0\t300\t-300\t1\t100\t0\t150\t0;\n",
    )
    assert "\t2\t50\t0\t300\t-300\t1\t100\t0\t" in text  # the unit out of service
    path = tmp_path / "case6_mismatch.m"
    path.write_text(text)
    raw, _ = load_raw(path)
    g = load_grid(path)
    np.testing.assert_allclose(raw.power, [1.0, 0.7, 0.9, -1.0, -0.9, -0.9], atol=1e-12)
    assert g.metadata["balanced_mismatch_pu"] == pytest.approx(-0.2)
    assert g.metadata["balanced_mismatch_fraction_of_load"] == pytest.approx(0.2 / 3.0)
    np.testing.assert_allclose(g.power, [1.08, 0.76, 0.96, -1.0, -0.9, -0.9], atol=1e-12)


def test_balancing_spreads_mismatch_over_generators_by_rating():
    raw, _ = load_raw(DATA / "case5_traps.m")
    g = load_grid(DATA / "case5_traps.m")
    assert abs(g.power.sum()) < 1e-12
    delta = g.power - raw.power
    gens = g.is_generator
    np.testing.assert_allclose(delta[~gens], 0, atol=1e-15)
    np.testing.assert_allclose(delta[gens] / delta[gens].sum(), [250 / 400, 150 / 400])
    assert g.metadata["balanced_mismatch_pu"] == pytest.approx(raw.power.sum())


@pytest.mark.parametrize("name", ALL)
def test_every_shipped_case_prepares_balanced_connected_definite(name, shipped_grid):
    g = shipped_grid(name)
    assert abs(g.power.sum()) < 1e-9
    assert len(np.unique(g.bus_numbers)) == g.n_buses
    assert count_negative_eigenvalues(g.susceptance_laplacian()) == 0
    assert g.metadata["licence"] and g.metadata["source"]
    if name.startswith("pegase"):
        assert g.metadata["licence"] == "CC-BY-4.0" and "Josz" in g.metadata["citation"]


@pytest.mark.parametrize(
    "name, raw_negatives, n_prepared",
    [
        ("case300", 1, 299),
        ("iceland", 1, 187),
        ("pegase9241", 16, 9216),
    ],
)
def test_negative_reactances_are_kron_reduced(name, raw_negatives, n_prepared, shipped_grid):
    """Negative-reactance branches make the Laplacian indefinite; the default minimal Kron
    reduction of their zero-injection end buses restores positive semi-definiteness."""
    raw, branches = load_raw(name)
    assert (branches["x"] < 0).sum() == raw_negatives
    assert count_negative_eigenvalues(raw.susceptance_laplacian()) > 0
    g = shipped_grid(name)
    assert g.n_buses == n_prepared
    (step,) = g.metadata["kron_reductions"]
    assert len(step["eliminated_buses"]) == raw.n_buses - n_prepared
    assert not np.isin(step["eliminated_buses"], g.bus_numbers).any()


def test_indefinite_without_reduction_is_a_clear_error():
    with pytest.raises(GridError, match="negative eigenvalue"):
        load_grid("iceland", kron="none")


def test_bus_numbers_are_the_cases_own(shipped_grid):
    assert shipped_grid("case118").bus_numbers.tolist() == list(range(1, 119))


def test_gb_small_reactances_merge_and_reduce_stiffness(shipped_grid):
    """GB has 70 branches with |x| < 1e-4 pu; merging their buses tames the stiffness."""
    _, branches = load_raw("gb")
    assert (np.abs(branches["x"]) < 1e-4).sum() == 70
    g = shipped_grid("gb")
    merged = shipped_grid("gb", merge_below=1e-4)
    assert merged.metadata["merged_branches"] == 70
    assert merged.n_buses < g.n_buses
    assert abs(merged.power.sum()) < 1e-9
    l2a, lna = extreme_eigenvalues(g.susceptance_laplacian())
    l2b, lnb = extreme_eigenvalues(merged.susceptance_laplacian())
    assert lna / l2a > 1e6
    assert lnb / l2b < lna / l2a / 5


def test_kron_onto_generators_keeps_static_response(shipped_grid):
    """Onto generator buses: the reduced matrix is a Laplacian, and the DC angles on the kept
    buses are unchanged (static limit of the dynamics on the kept buses)."""
    from gridnoise.operating_point import dc_angles

    full = shipped_grid("case118", kron="none")
    red = shipped_grid("case118", kron="generators")
    assert red.n_buses == full.n_generators
    lap = red.susceptance_laplacian().toarray()
    np.testing.assert_allclose(lap, lap.T, atol=1e-9)
    np.testing.assert_allclose(lap.sum(1), 0, atol=1e-9)
    assert (lap - np.diag(np.diag(lap)) <= 1e-12).all()
    kept = full.index_of(red.bus_numbers)
    ref_full = kept[0]
    th_full = dc_angles(full, ref_full)
    th_red = dc_angles(red, 0)
    np.testing.assert_allclose(th_red, th_full[kept], atol=1e-10)


def test_synthetic_grids_are_reproducible_and_connected():
    a, b = (
        random_geometric(40, seed=3, power_scale=0.1),
        random_geometric(40, seed=3, power_scale=0.1),
    )
    np.testing.assert_array_equal(a.edges, b.edges)
    np.testing.assert_array_equal(a.power, b.power)
    from gridnoise.network import is_connected

    assert is_connected(a.n_buses, a.edges)
    r = ring(12)
    assert r.n_branches == 12 and np.allclose(r.susceptance, 1.0)
    assert laplacian(12, r.edges, r.susceptance).diagonal().tolist() == [2.0] * 12


def test_bad_name_lists_the_available_grids():
    with pytest.raises(GridError, match="available: gb, pegase1354"):
        load_grid("pegase0")


@pytest.mark.parametrize(
    "path, match",
    [
        (DATA / "broken.m", "broken.m.*not a readable MATPOWER case"),
        (DATA / "missing.m", "missing.m.*does not exist"),
    ],
)
def test_unreadable_case_file_names_the_file(path, match):
    with pytest.raises(GridError, match=match):
        load_grid(path)
