"""The stiff scheme: its sparse solve, one step against the textbook form, and its accuracy
against a fine-step reference."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from test_dynamics_system import random_system

from gridnoise.dynamics import SwingSystem, propagate, rk4_stability_limit, simulate
from gridnoise.dynamics._stiff import (
    _ALPHA,
    _B,
    _GAMMA_OFF,
    ROS34PW2_GAMMA,
    _solve,
    factor_order,
    factorise,
    ros34pw2_transformed,
)
from gridnoise.dynamics._system import permuted
from gridnoise.noise import LevyNoise


def _reduced_matrix(system, dt):
    hg = dt * ROS34PW2_GAMMA
    return (system.laplacian + sp.diags(system.inertia / hg**2 + system.damping / hg)).tocsc()


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_pivot_order_factor_solves_the_reduced_system_in_place(seed):
    # one LU of K = L + diag(m/(hγ)² + d/(hγ)) in its pivot order (no permutation, the
    # same fill), applied in place to R right-hand sides at once
    base = random_system(n=30, seed=seed, first_order=0.5, b=(1.0, 50.0))
    dt = 0.01
    system = permuted(base, factor_order(base, dt))
    factor = factorise(system, dt, natural=True)
    assert factor.natural
    assert factor.nnz == factorise(base, dt).nnz
    rhs = np.random.default_rng(0).normal(size=(30, 9))
    x = rhs.copy()
    _solve(x, np.uint64(0), np.uint64(9), *factor.solve_arrays())
    np.testing.assert_allclose(
        x, spla.spsolve(_reduced_matrix(system, dt), rhs), rtol=1e-12, atol=1e-14
    )
    plain = factorise(base, dt)
    assert not plain.natural  # minimum degree reorders these graphs
    with pytest.raises(ValueError, match="permutations"):
        plain.solve_arrays()


def _dense_ros34pw2_step(system, delta, omega, dt):
    """One ROS34PW2 step in its textbook form (Hairer & Wanner IV 7.4, W = J(θ⁰)).

    (I − hγ W) k_i = h f(y + Σ_j α_ij k_j) + h W Σ_j γ_ij k_j,  y₁ = y + Σ_i b_i k_i,
    on y = (δ, ω at second-order nodes) with dense matrices: independent of the
    kernel's transformed variables, its reduction to one N × N system, its sparse
    factor in pivot order and its in-place solves.
    """
    n = system.n_nodes
    g = np.flatnonzero(system.second_order)
    lo = np.flatnonzero(~system.second_order)
    m, d = np.asarray(system.inertia), np.asarray(system.damping)
    heads, tails = system.edges.T
    b, d0 = np.asarray(system.susceptance), np.asarray(system.edge_delta0)

    def split(y):
        return y[:n], y[n:]

    def f(y):
        dl, wg = split(y)
        flow = b * np.sin(d0 + dl[heads] - dl[tails])
        force = np.bincount(heads, flow, n) - np.bincount(tails, flow, n)
        net = np.asarray(system.power) - force
        ddot = np.zeros(n)
        ddot[g] = wg
        ddot[lo] = net[lo] / d[lo]
        return np.concatenate([ddot, (net[g] - d[g] * wg) / m[g]])

    lap = system.laplacian.toarray()
    ng = len(g)
    jac = np.zeros((n + ng, n + ng))
    jac[g, n + np.arange(ng)] = 1.0
    jac[lo, :n] = -lap[lo] / d[lo, None]
    jac[n:, :n] = -lap[g] / m[g, None]
    jac[n:, n:] = np.diag(-d[g] / m[g])
    alpha, gam = _ALPHA, _GAMMA_OFF
    y = np.concatenate([delta, omega[g]])
    lhs = np.eye(n + ng) - dt * ROS34PW2_GAMMA * jac
    ks = []
    for i in range(4):
        stage = y + sum(alpha[i, j] * ks[j] for j in range(i))
        coupled = sum(gam[i, j] * ks[j] for j in range(i)) if i else np.zeros_like(y)
        ks.append(np.linalg.solve(lhs, dt * f(stage) + dt * jac @ coupled))
    y1 = y + sum(_B[i] * ks[i] for i in range(4))
    w1 = np.zeros(n)
    w1[g] = y1[n:]
    return y1[:n], w1


@pytest.mark.parametrize("seed", [1, 2])
def test_one_kernel_step_is_the_textbook_ros34pw2_step(seed):
    # the kernel's step (rows in pivot order, each stage solved in place) against the
    # textbook form on dense matrices, nonlinear forces, from a state off θ⁰
    system = random_system(n=12, seed=seed, first_order=0.5, b=(5.0, 80.0))
    rng = np.random.default_rng(seed)
    delta = rng.normal(scale=0.2, size=12)
    omega = np.where(system.second_order, rng.normal(scale=0.5, size=12), 0.0)
    dt = 0.02
    d1, w1 = propagate(system, delta[:, None], omega[:, None], dt=dt, n_steps=1, scheme="ros34pw2")
    want_d, want_w = _dense_ros34pw2_step(system, delta, omega, dt)
    np.testing.assert_allclose(d1[:, 0], want_d, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(w1[:, 0], want_w, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(d1[:, 0] - delta)) > 1e-3  # the step moved the state


def test_ros34pw2_is_stiffly_accurate_so_the_step_is_the_last_stage_plus_its_u():
    # the kernel completes a step as y ← z₄ + u₄ (no pass over the four stages): that
    # needs b = the last row of α + Γ (textbook form), i.e. m = (a₄₁, a₄₂, a₄₃, 1) in
    # the transformed variables u = Γ k
    a, _, m, gamma = ros34pw2_transformed()
    np.testing.assert_allclose(_B, (_ALPHA + _GAMMA_OFF)[3] + [0, 0, 0, gamma], rtol=0, atol=1e-15)
    # (to the rounding of the inverse of Γ that both come from: 9e-16 on these ~1-4 values)
    np.testing.assert_allclose(m, [*a[3, :3], 1.0], rtol=0, atol=2e-15)


def stiff_system() -> SwingSystem:
    """Six first-order loads with Σ_j B_ij / d ~ 10⁴ s⁻¹ and four machines, d/m = 0.3 /s
    plus a load damping of 0.1 (the ``realistic`` profile's pattern): RK4 needs
    dt < 1.1e-4 s."""
    base = random_system(
        n=10, seed=1, first_order=0.6, b=(200.0, 500.0), d=(0.1, 0.1), m=(0.5, 2.0)
    )
    return SwingSystem(
        base.edges,
        base.susceptance,
        base.power,
        base.inertia,
        0.1 + 0.3 * base.inertia,
        base.theta0,
    )


@pytest.mark.parametrize("tau0", [1.0, 0.1])
def test_ros34pw2_variance_against_a_fine_rk4_reference(tau0):
    # common random numbers: the ROS34PW2 run at dt holds the exact step averages of
    # the reference's noise path (noise_substeps), both sample every 0.02 s, so the
    # difference in κ2 is the discretisation error alone. Measured here: ≤ 0.7% at
    # dt = 0.005 s, ≈ 2–4% at 0.01 s, 10–18% at 0.02 s (order ≈ 2.2: the O(dt²) of the
    # noise hold and the numerical damping of the 0.18 s machine modes)
    system = stiff_system()
    fine = 1e-4
    assert rk4_stability_limit(system) > fine
    noise = LevyNoise(sigma=0.05, skewness=0.5, kurtosis=1.0, tau0=tau0)
    kw = dict(duration=40.0, burn_in=10.0, realisations=8, seed=5)
    ref = simulate(system, noise, [2], dt=fine, scheme="rk4", sample_every=200, **kw)
    errors = []
    for dt in (0.01, 0.005):
        k = int(round(dt / fine))
        res = simulate(
            system,
            noise,
            [2],
            dt=dt,
            scheme="ros34pw2",
            noise_substeps=k,
            sample_every=200 // k,
            **kw,
        )
        errors.append(np.max(np.abs(res.variance / ref.variance - 1.0)))
    assert errors[1] < 0.01
    assert 3.0 < errors[0] / errors[1] < 8.0
