"""The ensemble driver: exact linear variances, statistics plumbing, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from test_dynamics_system import ring_system

from gridnoise.dynamics import simulate
from gridnoise.noise import LevyNoise
from gridnoise.statistics import MomentAccumulator


def lyapunov_variance(system, source, sigma, tau0, m, d):
    """Exact stationary Var(x_i) of `eq:swinglin` driven by Gaussian OU noise.

    Modes α ≥ 2 of L (x = Σ_α c_α u_α drops the zero mode): m c̈ + d ċ + λ c = u_α,s p,
    dp = −p/τ0 dt + √(2σ²/τ0) dW; the joint covariance solves A Σ + Σ Aᵀ + Q = 0.
    """
    lam, vecs = np.linalg.eigh(system.laplacian.toarray())
    lam, vecs = lam[1:], vecs[:, 1:]
    k = len(lam)
    a = np.zeros((2 * k + 1, 2 * k + 1))
    a[:k, k : 2 * k] = np.eye(k)
    a[k : 2 * k, :k] = -np.diag(lam) / m
    a[k : 2 * k, k : 2 * k] = -(d / m) * np.eye(k)
    a[k : 2 * k, 2 * k] = vecs[source] / m
    a[2 * k, 2 * k] = -1.0 / tau0
    q = np.zeros_like(a)
    q[2 * k, 2 * k] = 2.0 * sigma**2 / tau0
    cov = sla.solve_continuous_lyapunov(a, -q)[:k, :k]
    return np.einsum("ia,ab,ib->i", vecs, cov, vecs)


@pytest.mark.parametrize("tau0", [0.3, 3.0])
def test_linear_variance_matches_the_exact_lyapunov_solution(tau0):
    # Gaussian OU feed-in at node 0 of a ring: the simulated stationary variance of
    # every node agrees with the closed form within 4 batch-means standard errors
    # (≈1.3% each here; the O(dt²) hold bias is ~1e-4, far below)
    system = ring_system(n=5, b=2.0, m=1.0, d=0.5)
    noise = LevyNoise(sigma=0.02, skewness=0.0, kurtosis=0.0, tau0=tau0)
    res = simulate(
        system,
        noise,
        [0],
        dt=0.01,
        duration=420.0,
        burn_in=20.0,
        realisations=64,
        seed=11,
        dynamics="linear",
    )
    exact = lyapunov_variance(system, 0, 0.02, tau0, 1.0, 0.5)
    z = (res.variance - exact) / res.variance_stderr
    assert np.all(np.abs(z) < 4.0), z
    assert np.all(res.variance_stderr < 0.02 * exact)


def test_linear_and_nonlinear_variances_differ_at_order_sigma():
    # the noise path scales exactly with σ (same seed), so the linear variance scales as
    # σ² and the nonlinear correction (sin's curvature meeting the skewed noise) makes
    # the relative difference O(σ): 4× less noise, 4× smaller difference
    system = ring_system(n=5, b=2.0, m=1.0, d=0.5, spread=0.3)
    rel = []
    for sigma in (0.04, 0.01):
        noise = LevyNoise(sigma=sigma, skewness=0.8, kurtosis=2.0, tau0=1.0)
        kw = dict(dt=0.01, duration=60.0, burn_in=10.0, realisations=8, seed=3)
        lin = simulate(system, noise, [0], dynamics="linear", **kw)
        non = simulate(system, noise, [0], dynamics="nonlinear", **kw)
        rel.append(np.max(np.abs(non.variance / lin.variance - 1.0)))
    assert rel[0] < 0.01
    np.testing.assert_allclose(rel[0] / rel[1], 4.0, rtol=0.15)


def test_same_seed_same_bits_other_seed_other_result():
    system = ring_system(n=6)
    noise = LevyNoise(sigma=0.05, skewness=0.5, kurtosis=1.0, tau0=0.5)
    kw = dict(dt=0.01, duration=20.0, burn_in=2.0, realisations=5)
    a = simulate(system, noise, [1, 4], seed=42, **kw)
    b = simulate(system, noise, [1, 4], seed=42, **kw)
    c = simulate(system, noise, [1, 4], seed=43, **kw)
    for name in ("mean", "variance", "skewness", "kurtosis", "variance_stderr"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.variance, c.variance)


def test_statistics_histograms_and_series_agree_with_the_samples():
    # with every node observed and every sample kept, the series is the sample stream
    # itself: its pooled moments, histogram counts and sample count must match
    system = ring_system(n=4)
    noise = LevyNoise(sigma=0.05, skewness=0.5, kurtosis=1.0, tau0=0.5)
    res = simulate(
        system,
        noise,
        [0],
        dt=0.01,
        duration=30.0,
        burn_in=5.0,
        realisations=6,
        seed=1,
        sample_every=2,
        observe=np.arange(4),
        series_every=1,
        histogram_bins=16,
    )
    n_per_real = (3000 - 500) // 2
    assert res.series.shape == (n_per_real, 4, 6)
    assert res.n_samples == n_per_real * 6
    np.testing.assert_allclose(res.series.sum(axis=1), 0.0, atol=1e-15)  # mean removed
    acc = MomentAccumulator.from_block(res.series.transpose(0, 2, 1).reshape(-1, 4))
    np.testing.assert_allclose(res.variance, acc.cumulants()[2], rtol=1e-10)
    np.testing.assert_allclose(res.skewness, acc.standardized()[0], rtol=1e-8)
    assert np.all(res.histogram_counts.sum(axis=1) == res.n_samples)
    assert res.histogram_edges.shape == (4, 17)
    sub = simulate(
        system,
        noise,
        [0],
        dt=0.01,
        duration=30.0,
        burn_in=5.0,
        realisations=6,
        seed=1,
        sample_every=2,
        observe=[2],
        series_every=5,
    )
    np.testing.assert_array_equal(sub.series, res.series[::5, [2], :])
    # the measured cumulants of the held noise are those of the step averages
    expected = noise.step_average_cumulants(0.01)[2]
    assert abs(res.noise_cumulants[2][0] / expected - 1.0) < 0.2


@pytest.mark.parametrize("profile", ["homogeneous", "realistic"])  # RK4, ROS34PW2
@pytest.mark.parametrize("reference", ["mean", "weighted"])
def test_series_at_some_nodes_are_their_rows_of_the_series_at_all(
    shipped_grid, operating_point, profile, reference
):
    # the kernel keeps only the observation nodes' rows of each sample (in its locality
    # order, not the grid's): a few nodes, unsorted, must get exactly their rows of the
    # series at every node, with either angle reference and with 2 threads
    from gridnoise.dynamics import SwingSystem
    from gridnoise.inertia import inertia_profile

    grid = shipped_grid("case118")
    kw = dict(m=1.0, d=0.5) if profile == "homogeneous" else {}
    system = SwingSystem.from_grid(
        grid, operating_point("case118").theta, *inertia_profile(grid, profile, **kw)
    )
    n = system.n_nodes
    weights = None
    if reference == "weighted":
        weights = np.linspace(1.0, 2.0, n) / np.linspace(1.0, 2.0, n).sum()
    noise = LevyNoise(sigma=0.02, skewness=0.5, kurtosis=1.0, tau0=0.5)
    kw = dict(dt=0.01, duration=2.0, burn_in=0.5, realisations=16, seed=5, angle_weights=weights)
    every = simulate(system, noise, [7], observe=np.arange(n), series_every=1, **kw)
    # node i's series is node i's: pooled, it gives the streamed variance, node by node
    acc = MomentAccumulator.from_block(every.series.transpose(0, 2, 1).reshape(-1, n))
    np.testing.assert_allclose(every.variance, acc.cumulants()[2], rtol=1e-10)
    some = [90, 7, 3, 41]
    picked = simulate(
        system, noise, [7], observe=some, series_every=3, threads=2, histogram_bins=8, **kw
    )
    np.testing.assert_array_equal(picked.series, every.series[::3][:, some, :])
    assert picked.series.shape == (50, 4, 16)
    assert np.all(picked.histogram_counts.sum(axis=1) == picked.n_samples)


def test_noise_substeps_share_the_noise_path():
    # dt = 0.02 with 2 noise substeps holds the exact average of the dt = 0.01 path:
    # the linear response of a slow system then differs only by the O(dt²) scheme error
    system = ring_system(n=5, b=1.0, m=1.0, d=0.5)
    noise = LevyNoise(sigma=0.02, skewness=0.5, kurtosis=1.0, tau0=2.0)
    kw = dict(duration=40.0, burn_in=10.0, realisations=4, seed=9, dynamics="linear")
    fine = simulate(system, noise, [0], dt=0.01, sample_every=2, **kw)
    coarse = simulate(system, noise, [0], dt=0.02, noise_substeps=2, **kw)
    other = simulate(system, noise, [0], dt=0.02, **kw)
    assert np.max(np.abs(coarse.variance / fine.variance - 1.0)) < 1e-3
    assert np.max(np.abs(other.variance / fine.variance - 1.0)) > 1e-2


def test_fused_statistics_equal_batch_statistics_of_the_samples():
    # the kernel's per-batch sums (blocks ending on batch boundaries, an unfinished
    # last batch) give what BatchStatistics makes of the same samples, and the same
    # bits whether or not a sample buffer (series) is written
    from gridnoise.statistics import BatchStatistics

    system = ring_system(n=5, m=1.0, d=0.5)
    noise = LevyNoise(sigma=0.05, skewness=0.4, kurtosis=1.0, tau0=0.3)
    kw = dict(
        dt=0.01,
        duration=8.0,
        burn_in=0.5,
        realisations=3,
        seed=4,
        sample_every=3,
        batch_length=37,
    )
    res = simulate(system, noise, [1], observe=np.arange(5), series_every=1, **kw)
    bare = simulate(system, noise, [1], **kw)
    ref = BatchStatistics((5, 3), 37, realisation_axis=1)
    ref.update(res.series)
    expected = ref.result()
    assert res.n_batches == bare.n_batches == expected["n_batches"]
    for name in ("mean", "variance", "skewness", "kurtosis"):
        for key in (name, f"{name}_stderr"):
            assert np.array_equal(getattr(res, key), getattr(bare, key))
            np.testing.assert_allclose(getattr(res, key), expected[key], rtol=1e-9, atol=1e-15)
