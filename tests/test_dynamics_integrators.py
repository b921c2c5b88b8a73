"""Deterministic accuracy of the schemes: relaxation, convergence orders, R-splitting."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_dynamics_system import random_system, ring_system

from gridnoise.dynamics import propagate, simulate
from gridnoise.noise import LevyNoise


def swing_rhs(system, forcing_nodes, forcing_values):
    """Right-hand side of `eq:generators` on y = (δ (N), ω of second-order nodes)."""
    n = system.n_nodes
    gen = np.flatnonzero(system.second_order)
    load = np.flatnonzero(~system.second_order)
    i, j = system.edges.T
    p = system.power.copy()
    p[forcing_nodes] += forcing_values

    def rhs(_t, y):
        delta = y[:n]
        theta = system.theta0 + delta
        flow = system.susceptance * np.sin(theta[i] - theta[j])
        net = p - (np.bincount(i, flow, n) - np.bincount(j, flow, n))
        out = np.empty_like(y)
        out[gen] = y[n:]
        out[load] = net[load] / system.damping[load]
        out[n:] = (net[gen] - system.damping[gen] * y[n:]) / system.inertia[gen]
        return out

    return rhs


def reference_trajectory(system, y0, pieces, piece_length, nodes):
    """DOP853 (rtol = atol = 1e-12) across piecewise-constant forcing, piece by piece."""
    y = y0.copy()
    for k, values in enumerate(pieces):
        sol = solve_ivp(
            swing_rhs(system, nodes, values),
            (k * piece_length, (k + 1) * piece_length),
            y,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
        )
        y = sol.y[:, -1]
    return y


def _case(seed=4):
    system = random_system(n=6, seed=seed, first_order=0.4)
    rng = np.random.default_rng(seed)
    delta0 = rng.normal(scale=0.2, size=system.n_nodes)
    omega0 = rng.normal(scale=0.3, size=system.n_nodes) * system.second_order
    nodes = np.array([0, 3])
    pieces = rng.normal(scale=0.3, size=(10, 2))
    return system, delta0, omega0, nodes, pieces


def _errors(scheme, dts, piece=0.1):
    system, delta0, omega0, nodes, pieces = _case()
    gen = system.second_order
    ref = reference_trajectory(system, np.concatenate([delta0, omega0[gen]]), pieces, piece, nodes)
    errors = []
    for dt in dts:
        per = int(round(piece / dt))
        forcing = np.repeat(pieces, per, axis=0)[:, :, None]
        d, w = propagate(
            system,
            delta0[:, None],
            omega0[:, None],
            dt=dt,
            n_steps=len(forcing),
            sources=nodes,
            forcing=forcing,
            scheme=scheme,
        )
        got = np.concatenate([d[:, 0], w[gen, 0]])
        errors.append(np.max(np.abs(got - ref)))
    return np.array(errors)


def test_rk4_converges_at_fourth_order_to_dop853():
    # nonlinear swing equations with mixed first/second-order nodes, forcing piecewise
    # constant with jumps on the step grid: classical RK4 is order 4, error ratio 2⁴ = 16
    # under step halving (the DOP853 reference is ~1e-12, far below the errors)
    errors = _errors("rk4", [0.01, 0.005, 0.0025])
    ratios = errors[:-1] / errors[1:]
    assert errors[-1] > 1e-10
    np.testing.assert_allclose(ratios, 16.0, rtol=0.12)


def test_ros34pw2_converges_at_third_order_with_frozen_jacobian():
    # W-method order 3 holds with the Jacobian frozen at θ⁰: ratio 2³ = 8 under halving
    errors = _errors("ros34pw2", [0.01, 0.005, 0.0025])
    ratios = errors[:-1] / errors[1:]
    assert errors[-1] > 1e-10
    np.testing.assert_allclose(ratios, 8.0, rtol=0.15)


@pytest.mark.parametrize("scheme", ["rk4", "ros34pw2"])
def test_noiseless_relaxation_to_the_operating_point(scheme):
    # a perturbed synchronous state relaxes back to θ⁰ up to a common shift (the zero
    # mode): every line returns to its operating-point angle difference and ω → 0;
    # the slowest relaxation time is ≲ 4 s, so 150 s damp 0.3 rad by e^{-37}
    system = random_system(n=7, seed=2, first_order=0.3)
    rng = np.random.default_rng(0)
    delta0 = rng.normal(scale=0.3, size=(system.n_nodes, 3))
    omega0 = rng.normal(scale=0.5, size=(system.n_nodes, 3))
    d, w = propagate(system, delta0, omega0, dt=0.01, n_steps=15_000, scheme=scheme)
    i, j = system.edges.T
    np.testing.assert_allclose(d[i] - d[j], 0.0, atol=1e-10)
    np.testing.assert_allclose(w, 0.0, atol=1e-10)


def test_realisations_are_bitwise_independent_of_batching_and_chunking():
    # columns never interact and see the same IEEE operations whether they run in a
    # vector loop or its remainder: any split of the realisations gives the same bits
    system = ring_system(n=9, m=0.0, d=0.7)
    rng = np.random.default_rng(5)
    delta0 = rng.normal(scale=0.1, size=(9, 13))
    forcing = rng.normal(scale=0.2, size=(200, 2, 13))
    whole, _ = propagate(system, delta0, dt=0.01, n_steps=200, sources=[1, 4], forcing=forcing)
    part, _ = propagate(
        system,
        delta0[:, 5:7],
        dt=0.01,
        n_steps=200,
        sources=[1, 4],
        forcing=np.ascontiguousarray(forcing[:, :, 5:7]),
    )
    assert np.array_equal(whole[:, 5:7], part)
    noise = LevyNoise(sigma=0.05, skewness=0.4, kurtosis=1.0, tau0=0.5)
    kwargs = dict(
        dt=0.01,
        duration=5.0,
        burn_in=1.0,
        realisations=11,
        seed=3,
        observe=np.arange(9),
        series_every=1,
    )
    a = simulate(system, noise, [2], chunk=64, **kwargs)
    b = simulate(system, noise, [2], chunk=4, **kwargs)
    assert np.array_equal(a.series, b.series)
    assert np.array_equal(a.variance, b.variance)
