"""RK4 stability bound, default steps, the scheme rule and the divergence errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_dynamics_system import random_system, ring_system

from gridnoise.dynamics import (
    SimulationError,
    SwingSystem,
    choose_scheme,
    max_stable_dt,
    propagate,
    rk4_stability_limit,
    simulate,
)
from gridnoise.dynamics._timestep import rk4_step_limit
from gridnoise.noise import LevyNoise


def test_ray_radii_match_the_known_rk4_region():
    # RK4's region meets the negative real axis at −2.7853 and the imaginary one at 2√2
    np.testing.assert_allclose(rk4_step_limit(np.array([-1.0])), 2.785293563, rtol=1e-6)
    np.testing.assert_allclose(rk4_step_limit(np.array([1j])), 2 * math.sqrt(2), rtol=1e-4)


@pytest.mark.parametrize("inertia", [1.0, 0.0])
def test_stability_limit_is_the_observed_blow_up_threshold(inertia):
    # ring of 8, B = 1: λ_N = 4 with the alternating eigenvector. Linear dynamics started
    # on that mode stays bounded 1% below the computed limit and blows up (a line passes
    # π/2: SimulationError) 1% above it, for the second-order (m = 1) and the
    # first-order (m = 0, limit 2.785 d/λ_N) node models
    system = ring_system(n=8, b=1.0, m=inertia, d=0.5, spread=0.0)
    limit = rk4_stability_limit(system)
    if inertia == 0.0:
        np.testing.assert_allclose(limit, 2.785293563 * 0.5 / 4.0, rtol=1e-6)
    mode = 1e-3 * (-1.0) ** np.arange(8)[:, None]
    d, _ = propagate(system, mode, dt=0.99 * limit, n_steps=3000, dynamics="linear")
    assert np.max(np.abs(d)) <= 1e-3
    with pytest.raises(SimulationError, match="loss of synchrony"):
        propagate(system, mode, dt=1.01 * limit, n_steps=3000, dynamics="linear")


def test_local_limit_never_exceeds_the_exact_spectral_limit():
    # heterogeneous m ≥ 0, d > 0: the node-local model must be safe (≤ the limit from
    # the Jacobian's eigenvalues) and not uselessly conservative
    ratios = []
    for seed in range(12):
        for share in (0.0, 0.5, 1.0):
            system = random_system(
                n=25, seed=seed, first_order=share, b=(1.0, 100.0), m=(0.1, 10.0), d=(0.05, 2.0)
            )
            ratios.append(rk4_stability_limit(system) / rk4_stability_limit(system, exact=True))
    assert max(ratios) <= 1.0
    assert min(ratios) >= 0.4


def test_dt_beyond_the_limit_is_refused_up_front():
    system = ring_system(n=8, b=1.0, m=0.0, d=0.5)
    noise = LevyNoise(sigma=0.01, skewness=0.0, kurtosis=0.0, tau0=1.0)
    limit = max_stable_dt(system, "rk4")
    with pytest.raises(ValueError, match="exceeds the rk4 stability limit"):
        simulate(
            system, noise, [0], dt=1.1 * limit, duration=10.0, realisations=2, seed=0, scheme="rk4"
        )
    assert max_stable_dt(system, "ros34pw2") == math.inf


def test_auto_rule_keeps_rk4_for_the_paper_case_and_goes_stiff_otherwise():
    paper = ring_system(n=10, b=5.0, m=1.0, d=0.5)
    assert choose_scheme(paper, 0.01, "auto") == ("rk4", 0.01)
    assert choose_scheme(paper, None, "auto", tau0=1.0)[0] == "rk4"
    # stiff first-order loads: Σ B / d = 2·10⁴ s⁻¹, RK4 would need dt < 1.4e-4 s
    stiff = random_system(n=10, seed=1, first_order=0.6, b=(500.0, 1000.0), d=(0.1, 0.1))
    assert rk4_stability_limit(stiff) < 1e-3
    scheme, dt = choose_scheme(stiff, None, "auto", tau0=1.0)
    assert scheme == "ros34pw2" and dt == 0.01


def test_loss_of_synchrony_raises_with_parameters_and_blames_the_noise_not_dt():
    # two nodes sharing a line loaded at sin Δ⁰ = 0.9: noise of σ = 0.5 pu pushes the
    # angle difference past π/2 within a few seconds
    delta = math.asin(0.9)
    system = SwingSystem(
        edges=[[0, 1]],
        susceptance=[1.0],
        power=[0.9, -0.9],
        inertia=[1.0, 1.0],
        damping=[0.5, 0.5],
        theta0=[delta, 0.0],
    )
    noise = LevyNoise(sigma=0.5, skewness=0.0, kurtosis=0.0, tau0=1.0)
    with pytest.raises(SimulationError) as info:
        simulate(system, noise, [0], dt=0.01, duration=200.0, realisations=4, seed=0)
    err = info.value
    assert err.reason == "synchrony" and 0.0 < err.time < 200.0
    # dt = 0.01 s is far inside RK4's limit here: no smaller step is suggested
    assert rk4_stability_limit(system) > 0.1
    assert err.safe_dt == 0.01 and err.parameters["dt"] == 0.01
    assert "seed" in str(err) and "safe dt" not in str(err)
    assert "the noise itself drives the grid out of synchrony" in str(err)
    named = err.with_sources([101])
    assert named.parameters["sources"] == [101] and "'sources': [101]" in str(named)
    assert "'sources': [0]" in str(err)


def test_loss_of_synchrony_near_the_stability_limit_suggests_a_safe_dt():
    """A step within a factor of two of RK4's limit is suspected: half the limit is
    suggested. Same two-node system, dt at 0.9 of the limit."""
    delta = math.asin(0.9)
    system = SwingSystem(
        edges=[[0, 1]],
        susceptance=[1.0],
        power=[0.9, -0.9],
        inertia=[1.0, 1.0],
        damping=[0.5, 0.5],
        theta0=[delta, 0.0],
    )
    limit = rk4_stability_limit(system)
    dt = 0.9 * limit
    noise = LevyNoise(sigma=0.5, skewness=0.0, kurtosis=0.0, tau0=1.0)
    with pytest.raises(SimulationError) as info:
        simulate(
            system, noise, [0], dt=dt, duration=2000 * dt, realisations=4, seed=0, scheme="rk4"
        )
    err = info.value
    assert err.safe_dt == pytest.approx(0.5 * limit)
    assert f"a safe dt for a rerun is {0.5 * limit:.3g} s" in str(err)
