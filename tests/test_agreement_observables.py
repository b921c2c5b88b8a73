"""Simulated frequency and line-flow statistics against exact theory (issue 12).

As tests/test_agreement.py for the angles: one Lévy-OU source, linearised dynamics
(``eq:swinglin``) integrated by the ensemble kernels with ``observables``, compared
element by element with :func:`gridnoise.theory.frequency_cumulants` and
:func:`~gridnoise.theory.flow_cumulants` through ``z = (simulated − theory) / stderr``
(batch means over independent realisations). Elements see the same noise path, so their
z are strongly correlated; as there we test the z at the source (frequency) or on the
line of largest flow variance (flows), ``|z| < 4``, and the median z, ``|median z| < 3``.

Exceedance and upcrossings: with near-Gaussian noise the simulated fraction of time with
|δf| > u and the rate of upcrossings of +u agree with the Gaussian tail and Rice's formula
of the exact variances within 4 standard errors; with strongly skewed noise at long τ0
the Edgeworth estimate from the exact κ3, κ4 is closer to the simulated fraction than the
Gaussian one (both printed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gridnoise.dynamics import SwingSystem, simulate
from gridnoise.grids import load_grid
from gridnoise.inertia import inertia_profile
from gridnoise.noise import LevyNoise
from gridnoise.operating_point import solve_operating_point
from gridnoise.theory import (
    edgeworth_exceedance,
    flow_cumulants,
    frequency_cumulants,
    frequency_derivative_variance,
    gaussian_exceedance,
    rice_upcrossings,
    standardize,
)

DATA = Path(__file__).parent / "data"
NAMES = ("variance", "skewness", "kurtosis")


@pytest.fixture(scope="module")
def case118(shipped_grid, operating_point):
    return shipped_grid("case118"), operating_point("case118")


@pytest.fixture(scope="module")
def user_case():
    grid = load_grid(DATA / "case5_rated.m")
    return grid, solve_operating_point(grid)


def _setup(case, profile, source_rank=3):
    grid, op = case
    kw = {"m": 1.0, "d": 0.5} if profile == "homogeneous" else {}
    m, d = inertia_profile(grid, profile, **kw)
    system = SwingSystem.from_grid(grid, op.theta, m, d)
    source = int(np.flatnonzero(grid.is_generator)[min(source_rank, grid.is_generator.sum() - 1)])
    return system, op.laplacian, m, d, source


def _run(
    case, profile, noise, *, realisations, duration, seed, threshold=0.2, source_rank=3, dt=None
):
    system, lap, m, d, source = _setup(case, profile, source_rank)
    res = simulate(
        system,
        noise,
        [source],
        duration=duration,
        burn_in=10.0,
        dt=dt,
        realisations=realisations,
        seed=seed,
        dynamics="linear",
        observables=["frequency", "flow"],
        frequency_threshold=threshold,
    )
    freq = standardize(frequency_cumulants(lap, m, d, [source], noise.tau0, noise.rates))
    flow = standardize(flow_cumulants(lap, m, d, [source], noise.tau0, system.edges, noise.rates))
    return res, freq, flow, (system, lap, m, d, source)


def _z(res, name, theory, at):
    out = {}
    for stat, th in zip(NAMES, theory, strict=True):
        z = (res.observables[f"{name}_{stat}"] - th) / res.observables[f"{name}_{stat}_stderr"]
        out[stat] = (z[at], np.median(z))
    return out


def _agree(case, profile, noise, **kw):
    """Run, and check frequency (at the source) and flows (largest-variance line)."""
    res, freq, flow, (_s, _l, _m, _d, source) = _run(case, profile, noise, **kw)
    _check(_z(res, "frequency", freq, source), "frequency")
    _check(_z(res, "flow", flow, int(np.argmax(flow[0]))), "flow")
    return res


def _check(zs, what):
    for stat, (z_at, z_med) in zs.items():
        assert abs(z_at) < 4, f"{what} {stat}: z = {z_at:.2f}"
        assert abs(z_med) < 3, f"{what} {stat}, median: z = {z_med:.2f}"


def test_simulated_frequency_and_flow_cumulants_agree_with_exact_theory(case118):
    noise = LevyNoise(sigma=0.01, skewness=-0.5, kurtosis=2.0, tau0=1.0)
    res = _agree(case118, "homogeneous", noise, realisations=64, duration=60.0, seed=[12, 1])
    assert res.n_batches >= 64


@pytest.mark.slow
def test_realistic_inertia_frequencies_need_a_step_that_resolves_the_fast_modes(case118):
    """``realistic`` case118 (small m at some generators: local oscillations of ~0.1 s).

    At the angles' step rule's dt = 0.01 s, which holds their κ2 to < 1%, the L-stable
    ROS34PW2 damps those oscillations and the source's frequency variance comes out ~40%
    low (measured: 4.6e-6 against 7.4e-6 Hz²); at dt = 1 ms it agrees with the theory.
    """
    noise = LevyNoise(sigma=0.01, skewness=-0.5, kurtosis=2.0, tau0=0.2)
    _agree(case118, "realistic", noise, realisations=32, duration=40.0, seed=[12, 1], dt=0.001)


def test_realistic_inertia_frequency_and_flow_agree_with_theory_at_the_default_step(case118):
    """``realistic`` case118 with ``dt`` omitted: the step rule for frequency and flows
    resolves the shortest local oscillation (0.046 s, 32 ROS34PW2 steps: ~1.4 ms) where the
    angles' rule alone (0.01 s) left the source's frequency variance 37% low."""
    noise = LevyNoise(sigma=0.01, skewness=-0.5, kurtosis=2.0, tau0=0.2)
    res = _agree(case118, "realistic", noise, realisations=16, duration=30.0, seed=[12, 5])
    assert res.scheme == "ros34pw2" and 1e-3 < res.dt < 1.5e-3


def test_user_matpower_file_frequency_and_flows_agree_with_theory(user_case):
    noise = LevyNoise(sigma=0.05, skewness=1.0, kurtosis=3.0, tau0=0.5)
    _agree(
        user_case, "realistic", noise, realisations=64, duration=60.0, seed=[12, 2], source_rank=0
    )


def test_near_gaussian_exceedance_and_upcrossings_match_gaussian_tail_and_rice(case118):
    noise = LevyNoise(sigma=0.01, skewness=0.0, kurtosis=0.05, tau0=1.0)
    system, lap, m, d, source = _setup(case118, "homogeneous")
    var = frequency_cumulants(lap, m, d, [source], 1.0, noise.rates, orders=(2,))[2]
    u = float(np.sqrt(var[source]))  # one standard deviation at the source (Hz)
    res, freq, _flow, _ = _run(
        case118, "homogeneous", noise, realisations=64, duration=60.0, seed=[12, 3], threshold=u
    )
    obs = res.observables
    dvar = frequency_derivative_variance(lap, m, d, [source], 1.0, noise.rates)
    tail = gaussian_exceedance(freq[0], u)
    rice = rice_upcrossings(freq[0], dvar, u)
    for name, theory in (("frequency_exceedance", tail), ("frequency_upcrossings", rice)):
        seen = obs[f"{name}_stderr"] > 0  # nodes whose |df| reaches u at all
        assert seen.sum() > 20
        z = np.full(len(seen), np.nan)
        z[seen] = (obs[name][seen] - theory[seen]) / obs[f"{name}_stderr"][seen]
        print(
            f"{name} at the source: simulated {obs[name][source]:.5g} ± "
            f"{obs[f'{name}_stderr'][source]:.2g}, theory {theory[source]:.5g}"
        )
        assert abs(z[source]) < 4, f"{name} at the source: z = {z[source]:.2f}"
        z_med = np.nanmedian(z)
        assert abs(z_med) < 3, f"{name}, median over nodes: z = {z_med:.2f}"


@pytest.mark.slow
def test_edgeworth_beats_gaussian_for_strongly_skewed_frequency(case118):
    """A node with skewness ~1 and kurtosis ~2 in its frequency (the Edgeworth series'
    range: far beyond, e.g. a source's frequency at long τ0 with kurtosis ~70, the
    truncated series is no longer an estimate)."""
    tau0 = 1.0
    noise = LevyNoise(sigma=0.01, skewness=1.2, kurtosis=2.0, tau0=tau0)
    system, lap, m, d, source = _setup(case118, "homogeneous")
    var, skew, kurt = standardize(frequency_cumulants(lap, m, d, [source], tau0, noise.rates))
    u = 2.0 * float(np.sqrt(var[source]))
    res = simulate(
        system,
        noise,
        [source],
        duration=200.0,
        burn_in=10.0,
        realisations=64,
        seed=[12, 4],
        dynamics="linear",
        observables=["frequency"],
        frequency_threshold=u,
    )
    sim = res.observables["frequency_exceedance"][source]
    err = res.observables["frequency_exceedance_stderr"][source]
    gauss = float(gaussian_exceedance(var[source], u))
    edge = float(edgeworth_exceedance(var[source], skew[source], kurt[source], u))
    print(
        f"P(|df| > {u:.3g} Hz) at the source (skewness {skew[source]:.2f}, kurtosis "
        f"{kurt[source]:.2f}): simulated {sim:.5f} ± {err:.5f}, Gaussian {gauss:.5f}, "
        f"Edgeworth {edge:.5f}"
    )
    assert abs(edge - sim) < abs(gauss - sim)
    assert abs(gauss - sim) > 3 * err, "the Gaussian tail should be measurably off"
