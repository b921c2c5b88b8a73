"""Simulation against exact theory on a real grid (issues 3 and 4).

One Lévy-OU source on the IEEE 118-bus grid; the linearised dynamics (``eq:swinglin``) is
integrated by the ensemble integrator and compared, node by node, with
:func:`gridnoise.theory.stationary_cumulants` at a short, an intermediate and a long τ0,
for homogeneous and for realistic (inhomogeneous, stiff) inertia.

Statistic: ``z_i = (simulated_i − theory_i) / stderr_i`` for variance, skewness and excess
kurtosis, stderr from batch means over independent realisations. All nodes see the same
noise realisation, so their z are strongly correlated: they are not 118 independent tests.
We test two numbers per statistic: the z at the source, ``|z_src| < 4``, and the median z
over nodes, ``|median z| < 3`` (for fully correlated nodes the median is one N(0, 1) draw;
the kurtosis standard errors are ~10% optimistic at these sample sizes, hence the margin).
"""

from __future__ import annotations

import numpy as np
import pytest

from gridnoise.dynamics import SwingSystem, simulate
from gridnoise.inertia import inertia_profile
from gridnoise.noise import LevyNoise
from gridnoise.theory import green_function, standardize, stationary_cumulants

A3, A4, SIGMA = -0.5, 2.0, 0.01
PROFILES = {"homogeneous": {"m": 1.0, "d": 0.5}, "realistic": {}}


@pytest.fixture(scope="module")
def case118(shipped_grid, operating_point):
    return shipped_grid("case118"), operating_point("case118")


def _setup(case118, profile):
    grid, op = case118
    m, d = inertia_profile(grid, profile, **PROFILES[profile])
    system = SwingSystem.from_grid(grid, op.theta, m, d)
    source = int(np.flatnonzero(grid.is_generator)[3])
    mm, dd = (m[0], d[0]) if profile == "homogeneous" else (m, d)
    return system, op.laplacian, mm, dd, source


def _compare(case118, profile, tau0, realisations, duration, seed):
    system, lap, m, d, source = _setup(case118, profile)
    noise = LevyNoise(sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=tau0)
    res = simulate(
        system,
        noise,
        [source],
        duration=duration,
        burn_in=10.0,
        realisations=realisations,
        seed=seed,
        dynamics="linear",
    )
    theory = standardize(stationary_cumulants(lap, m, d, [source], tau0, noise.rates))
    out = {}
    for name, th in zip(("variance", "skewness", "kurtosis"), theory, strict=True):
        z = (getattr(res, name) - th) / getattr(res, f"{name}_stderr")
        out[name] = (z[source], np.median(z))
    return out, res


@pytest.mark.parametrize("profile", list(PROFILES))
@pytest.mark.parametrize("tau0", [0.05, 1.0, 20.0])
def test_simulated_cumulants_agree_with_exact_theory(case118, profile, tau0):
    zs, res = _compare(case118, profile, tau0, realisations=64, duration=60.0, seed=[11, 3])
    assert res.n_batches >= 64
    for name, (z_src, z_med) in zs.items():
        assert abs(z_src) < 4, f"{name} at the source: z = {z_src:.2f}"
        assert abs(z_med) < 3, f"{name}, median over nodes: z = {z_med:.2f}"


@pytest.mark.slow
def test_long_tau0_high_precision(case118):
    """The same at 16× the samples, τ0 = 20 s, homogeneous: tighter error bars."""
    zs, _ = _compare(case118, "homogeneous", 20.0, realisations=256, duration=250.0, seed=[5])
    for name, (z_src, z_med) in zs.items():
        assert abs(z_src) < 4 and abs(z_med) < 3, name


def test_fraction_of_nodes_with_noise_cumulants_grows_with_tau0(case118):
    """Long τ0: standardized cumulants tend to the noise's (up to the sign of G1, paper
    eq_moments) — except near the sign change of G1, where skewness grows like √(τ0/t_c)
    and kurtosis like τ0/t_c. The fraction of nodes within 10% of a_p grows toward 1."""
    _, lap, m, d, source = _setup(case118, "homogeneous")
    sign = np.sign(green_function(lap, source, 1))
    fractions = []
    for tau0 in (2.0, 20.0, 200.0, 2000.0):
        noise = LevyNoise(sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=tau0)
        _, skew, kurt = standardize(stationary_cumulants(lap, m, d, [source], tau0, noise.rates))
        ok = (np.abs(skew / (A3 * sign) - 1) < 0.1) & (np.abs(kurt / A4 - 1) < 0.1)
        fractions.append(ok.mean())
    assert all(b >= a for a, b in zip(fractions, fractions[1:], strict=False)), fractions
    assert fractions[0] < 0.9 and fractions[-1] > 0.95, fractions
