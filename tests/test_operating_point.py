"""Operating point: DC cross-check against pandapower, Newton convergence, failure modes."""

from __future__ import annotations

import logging
import warnings

import numpy as np
import pytest

from gridnoise.grids import CATALOG, load_raw, ring
from gridnoise.grids._pandapower import net_from_case
from gridnoise.network import green_from_metrics, laplacian_pseudoinverse
from gridnoise.operating_point import (
    NoSynchronousState,
    dc_angles,
    line_flows,
    solve_operating_point,
)


@pytest.mark.parametrize("name", list(CATALOG))
def test_dc_angles_match_pandapower_rundcpp(name):
    """Before our balancing, the DC angles equal pandapower's rundcpp (slack takes the
    mismatch) to ~1e-10 rad, even with cond(L) up to 7e6."""
    import pandapower as pp

    grid, _ = load_raw(name)
    net = net_from_case(CATALOG[name].loader)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        logging.getLogger("pandapower").setLevel(logging.ERROR)
        pp.rundcpp(net)
    ref = grid.metadata["slack_index"]
    va = np.deg2rad(net.res_bus.va_degree.to_numpy())
    np.testing.assert_allclose(dc_angles(grid), va - va[ref], atol=1e-10)


@pytest.mark.parametrize("name", list(CATALOG))
def test_newton_converges_in_few_iterations(name, shipped_grid, operating_point):
    g, op = shipped_grid(name), operating_point(name)
    assert op.iterations <= 3
    assert op.residual < 1e-10
    i, j = g.edges.T
    flows = line_flows(g, op.theta)
    injected = np.bincount(i, flows, g.n_buses) - np.bincount(j, flows, g.n_buses)
    np.testing.assert_allclose(injected, g.power, atol=1e-9)
    assert op.max_angle_difference < np.pi / 2


def test_laplacian_is_cos_weighted(shipped_grid, operating_point):
    g, op = shipped_grid("case118"), operating_point("case118")
    lap = op.laplacian
    i, j = g.edges[0]
    assert lap[i, j] == pytest.approx(-g.susceptance[0] * np.cos(op.theta[i] - op.theta[j]))
    np.testing.assert_allclose(np.asarray(lap.sum(1)).ravel(), 0, atol=1e-9)


def test_green_function_identity_on_real_grid(operating_point):
    """Paper eq:grth: L⁺[i0, i] = −½[Ω − C₁⁻¹(i0) − C₁⁻¹(i) + 2Kf₁/n²] on case300."""
    lap = operating_point("case300").laplacian
    pinv = laplacian_pseudoinverse(lap)
    for src in (0, 57, 200):
        g1 = green_from_metrics(lap, src)
        np.testing.assert_allclose(g1, pinv[src], atol=1e-10 * np.abs(pinv).max())


def test_no_synchronous_state_names_the_most_loaded_line():
    base = ring(8, susceptance=1.0)
    p = np.zeros(8)
    p[0], p[4] = 3.0, -3.0  # 1.5 pu per path against B = 1: beyond the sin's maximum
    g = base.replace(power=p)
    with pytest.raises(NoSynchronousState, match=r"line \d+–\d+"):
        solve_operating_point(g)
