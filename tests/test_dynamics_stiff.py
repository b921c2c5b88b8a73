"""The stiff scheme: its sparse solve and its accuracy against a fine-step reference."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from test_dynamics_system import random_system

from gridnoise.dynamics import SwingSystem, rk4_stability_limit, simulate
from gridnoise.dynamics._stiff import factorise, lu_solve
from gridnoise.noise import LevyNoise


def test_reused_factor_solves_the_reduced_system_for_all_realisations():
    # one LU of K = L + diag(m/(hγ)² + d/(hγ)), applied to R right-hand sides at once
    system = random_system(n=30, seed=3, first_order=0.5, b=(1.0, 50.0))
    dt, gamma = 0.01, 0.435866521508459
    factor = factorise(system, dt)
    hg = dt * gamma
    k = (system.laplacian + sp.diags(system.inertia / hg**2 + system.damping / hg)).tocsc()
    rhs = np.random.default_rng(0).normal(size=(30, 9))
    out, tmp = np.zeros_like(rhs), np.zeros_like(rhs)
    lu_solve(rhs, out, tmp, np.uint64(0), np.uint64(9), *factor.as_tuple())
    np.testing.assert_allclose(out, spla.spsolve(k, rhs), rtol=1e-12, atol=1e-14)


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
