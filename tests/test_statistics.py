"""Streaming moments and batch-means error bars (gridnoise.statistics)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from scipy.signal import lfilter

from gridnoise.statistics import BatchStatistics, MomentAccumulator


def two_pass(x: np.ndarray, axis: int = 0) -> dict[str, np.ndarray]:
    """Reference central sums of the concatenated samples (plain two-pass)."""
    mean = x.mean(axis=axis)
    d = x - np.expand_dims(mean, axis)
    return {"mean": mean, **{f"m{p}": (d**p).sum(axis=axis) for p in (2, 3, 4)}}


def assert_matches(acc: MomentAccumulator, x: np.ndarray) -> None:
    """Accumulated moments equal the two-pass moments to 1e-12 of their natural scale."""
    ref = two_pass(x)
    d = np.abs(x - ref["mean"])
    assert np.array_equal(acc.count, np.full(acc.shape, float(x.shape[0])))
    assert np.all(np.abs(acc.mean - ref["mean"]) <= 1e-12 * d.max(axis=0))
    for p in (2, 3, 4):
        scale = (d**p).sum(axis=0)  # Σ|d|^p bounds the rounding of Σd^p
        error = np.abs(getattr(acc, f"m{p}") - ref[f"m{p}"])
        assert np.all(error <= 1e-12 * scale), (p, error / scale)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 80),
    cuts=st.lists(st.floats(0.0, 1.0), max_size=6),
    offset=st.floats(-10.0, 10.0),
    log_scale=st.floats(-6.0, 3.0),
)
def test_merge_of_random_splits_equals_two_pass(seed, n, cuts, offset, log_scale):
    """Pébay's pairwise merge is exact: any split of the samples gives the moments of the whole."""
    rng = np.random.default_rng(seed)
    scale = 10.0**log_scale
    x = offset * scale + scale * rng.gamma(2.0, size=(n, 3))  # skewed, so M3 != 0
    edges = sorted({0, n, *(int(c * n) for c in cuts)})
    pieces = [x[a:b] for a, b in zip(edges[:-1], edges[1:], strict=True)]

    streamed = MomentAccumulator.empty(3)
    for piece in pieces:
        streamed.update(piece)
    assert_matches(streamed, x)

    parts = [MomentAccumulator.from_block(p) for p in pieces]
    order = rng.permutation(len(parts))
    merged = MomentAccumulator.empty(3)
    for i in order:
        merged = parts[i].merge(merged)
    assert_matches(merged, x)


def test_reduce_pools_realisations_like_concatenation():
    """reduce(axis) over realisations equals the moments of all realisations' samples together."""
    rng = np.random.default_rng(3)
    x = 2.0 + rng.standard_gamma(3.0, size=(200, 7, 5))  # (samples, realisations, nodes)
    per_realisation = MomentAccumulator.from_block(x)  # shape (7, 5)
    pooled = per_realisation.reduce(0)
    assert_matches(pooled, x.reshape(-1, 5))
    both = per_realisation.reduce((0, 1))
    assert_matches(both, x.reshape(-1))


def test_from_block_along_inner_axis():
    """from_block(axis=1) treats axis 1 as samples (used for many batches at once)."""
    rng = np.random.default_rng(4)
    x = rng.standard_normal((4, 50, 6))
    acc = MomentAccumulator.from_block(x, axis=1)
    for b in range(4):
        sub = MomentAccumulator(acc.count[b], acc.mean[b], acc.m2[b], acc.m3[b], acc.m4[b])
        assert_matches(sub, x[b])


def exact_central_moments(x: np.ndarray) -> tuple[Fraction, Fraction, Fraction]:
    """Plug-in κ2, κ3, κ4 of the float values x in exact rational arithmetic."""
    values = [Fraction(float(v)) for v in x]
    n = len(values)
    mean = sum(values) / n
    m = [sum((v - mean) ** p for v in values) / n for p in (2, 3, 4)]
    return m[0], m[1], m[2] - 3 * m[0] ** 2


def test_large_offset_is_harmless():
    """θ⁰ ~ 1e3 with a spread ~1e-4: the streamed cumulants keep ~9 significant digits.

    The data are fl(1e3 + 1e-4 y), y ~ Gamma(3); the reference is the exact rational
    computation on those floats. Storing means of size 1e3 costs 1 ulp = 1.1e-13,
    i.e. 1e-9 of the spread, hence the tolerances. Raw power sums fail completely.
    """
    rng = np.random.default_rng(5)
    x = 1e3 + 1e-4 * rng.standard_gamma(3.0, size=600)
    k2, k3, k4 = exact_central_moments(x)
    acc = MomentAccumulator.empty(())
    for piece in np.array_split(x, [37, 38, 250, 401]):
        acc.update(piece)
    cum = acc.cumulants()
    sigma = float(k2) ** 0.5
    assert abs(cum[2] / float(k2) - 1) < 1e-9
    assert abs(cum[3] - float(k3)) < 1e-8 * sigma**3
    assert abs(cum[4] - float(k4)) < 1e-8 * sigma**4
    # The test is sensitive: the textbook raw-sum variance is wrong by orders of magnitude.
    raw_variance = np.mean(x**2) - np.mean(x) ** 2
    assert abs(raw_variance / float(k2) - 1) > 1e-3


def test_k_statistics_match_scipy():
    """cumulants(unbiased=True) are Fisher's k-statistics (scipy.stats.kstat)."""
    rng = np.random.default_rng(6)
    x = rng.standard_gamma(2.0, size=(37, 2))
    acc = MomentAccumulator.from_block(x[:10])
    acc.update(x[10:])
    k = acc.cumulants(unbiased=True)
    for p in (2, 3, 4):
        np.testing.assert_allclose(k[p], [stats.kstat(x[:, j], p) for j in range(2)], rtol=1e-12)


def test_empty_and_constant_give_nan_without_warning():
    """No samples, or zero variance: NaN estimates, no RuntimeWarning (warnings are errors)."""
    acc = MomentAccumulator.empty((2,))
    assert np.all(np.isnan(acc.cumulants()[2]))
    acc.update(np.ones((5, 2)))
    skew, kurt = acc.standardized()
    assert np.all(np.isnan(skew)) and np.all(np.isnan(kurt))
    np.testing.assert_array_equal(acc.cumulants()[2], 0.0)


def gamma_central_moments(k: float, order: int) -> np.ndarray:
    """Central moments μ_0..μ_order of Gamma(k, θ = 1), from E[x^n] = Γ(k + n)/Γ(k)."""
    raw = [math.prod(k + i for i in range(n)) for n in range(order + 1)]
    return np.array(
        [
            sum(math.comb(n, j) * raw[j] * (-k) ** (n - j) for j in range(n + 1))
            for n in range(order + 1)
        ]
    )


def influence_moments(coefficients: list[float], mu: np.ndarray) -> tuple[float, float]:
    """Variance and excess kurtosis of IF = Σ_i c_i d^i, d = x − mean, from central moments μ."""
    poly = np.polynomial.Polynomial(coefficients)

    def expectation(q: np.polynomial.Polynomial) -> float:
        return float(sum(c * mu[i] for i, c in enumerate(q.coef)))

    centred = poly - expectation(poly)
    var = expectation(centred**2)
    return var, expectation(centred**4) / var**2 - 3


def test_gamma_cumulants_within_standard_errors():
    """Gamma(k=4) samples: skewness 2/√k = 1, excess kurtosis 6/k = 1.5, variance k θ² = 4.

    50 realisations × 40 batches of 2,000 i.i.d. samples (B = 2,000 units, n = 4e6).
    (i) The pooled estimates agree with the exact values within 4 standard errors
    (plug-in bias ~1e-6, negligible). (ii) The standard errors equal the i.i.d.
    delta-method ones, √(Var[IF]/n) with IF the influence function of each statistic,
    from the exact Gamma central moments. Tolerance: 4 relative standard errors of a
    std estimated from B units, √((κ_u + 2)/(4(B − 1))), where the units' excess
    kurtosis κ_u = κ(IF)/L (L = 2,000) is also exact (moments up to order 16; the
    kurtosis' IF ~ d⁴ is heavy-tailed, κ(IF) ~ 10³).
    """
    rng = np.random.default_rng(7)
    k = 4.0
    bs = BatchStatistics((50,), batch_length=2000)
    for _ in range(4):
        bs.update(rng.gamma(k, 1.0, size=(20_000, 50)))
    r = bs.result()
    assert r["n_batches"] == 50 * 40
    exact = {"mean": k, "variance": k, "skewness": 2 / k**0.5, "kurtosis": 6 / k}
    for name, value in exact.items():
        assert abs(r[name] - value) < 4 * r[f"{name}_stderr"], (name, r[name], r[f"{name}_stderr"])

    mu = gamma_central_moments(k, 16)
    m2, m3, m4 = mu[2], mu[3], mu[4]
    influence = {
        "mean": [0, 1],
        "variance": [0, 0, 1],
        "skewness": [0, -3 * m2 / m2**1.5, -1.5 * m3 / m2**2.5, 1 / m2**1.5],
        "kurtosis": [0, -4 * m3 / m2**2, -2 * m4 / m2**3, 0, 1 / m2**2],
    }
    b = r["n_batches"]
    for name, coefficients in influence.items():
        var, kurt = influence_moments(coefficients, mu)
        tolerance = 4 * ((kurt / 2000 + 2) / (4 * (b - 1))) ** 0.5
        ratio = r[f"{name}_stderr"] / (var / 4e6) ** 0.5
        assert abs(ratio - 1) < tolerance, (name, ratio, tolerance)


def ar1(phi: float, n_steps: int, n_runs: int, rng: np.random.Generator) -> np.ndarray:
    """Stationary AR(1) with unit variance, shape (n_steps, n_runs)."""
    eps = np.sqrt(1 - phi**2) * rng.standard_normal((n_steps, n_runs))
    x0 = rng.standard_normal(n_runs)
    x, _ = lfilter([1.0], [1.0, -phi], eps, axis=0, zi=(phi * x0)[None, :])
    return x


def batch_mean_covariance(phi: float, length: int, n_batches: int) -> np.ndarray:
    """Exact covariance of the batch means of a unit-variance AR(1) process."""
    i = np.arange(length)
    var = np.exp(np.abs(i[:, None] - i[None, :]) * np.log(phi)).sum() / length**2
    lag = np.abs(np.arange(n_batches)[:, None] - np.arange(n_batches)[None, :])
    geometric = ((1 - phi**length) / (1 - phi)) ** 2 / length**2
    cov = np.where(lag == 0, var, phi ** np.maximum((lag - 1) * length + 1, 1) * geometric)
    return cov


def test_batch_means_stderr_of_ar1_mean_is_calibrated():
    """Batch-means error bars of an AR(1) mean (φ = 0.8, τ_int = 9 steps) are right.

    2,000 independent runs of 50 batches × 200 steps. The exact covariance C of the
    batch means gives E[stderr²] = (tr C − 1ᵀC1/B)/(B(B−1)) and the true variance of the
    mean 1ᵀC1/B² (they differ by ~3%: the batch-means bias for batches of 22 τ_int).
    (i) The average stderr² matches E[stderr²] within 4 standard errors of that average.
    (ii) The coverage of |mean| < 2 stderr matches 2 F_t(2 √k; B − 1) − 1, k the ratio of
    the two, within 4 binomial standard errors.
    """
    phi, length, n_batches, n_runs = 0.8, 200, 50, 2000
    rng = np.random.default_rng(8)
    bs = BatchStatistics((n_runs,), batch_length=length, realisation_axis=None)
    x = ar1(phi, length * n_batches, n_runs, rng)
    for piece in np.array_split(x, [123, 4000, 4001]):  # irregular updates
        bs.update(piece)
    r = bs.result()

    cov = batch_mean_covariance(phi, length, n_batches)
    total = cov.sum()
    expected_se2 = (np.trace(cov) - total / n_batches) / (n_batches * (n_batches - 1))
    true_var = total / n_batches**2
    se2 = r["mean_stderr"] ** 2
    assert abs(se2.mean() - expected_se2) < 4 * se2.std(ddof=1) / n_runs**0.5

    ratio = expected_se2 / true_var
    coverage = np.mean(np.abs(r["mean"]) < 2 * r["mean_stderr"])
    p = 2 * stats.t.cdf(2 * ratio**0.5, n_batches - 1) - 1
    assert abs(coverage - p) < 4 * (p * (1 - p) / n_runs) ** 0.5, (coverage, p)


def test_batch_means_stderr_of_ar1_variance_is_calibrated():
    """The variance's error bar of a Gaussian AR(1) (φ = 0.8) is right, without mean-removal bias.

    x² − 1 has autocovariance 2 φ^{2|k|}, so its batch means have the covariance
    2 C(φ², L, B) of the mean test, which gives E[stderr²] (batch-means bias −1.1%).
    (i) The average stderr² over 2,000 runs matches it within 4 standard errors (0.45%
    each): batch estimates about each batch's own mean would be 9% low here.
    (ii) It matches the run-to-run variance of the pooled variance (the true squared
    error), whose relative standard error √((κ4/κ2² + 2)/M) is computed from the sample.
    """
    phi, length, n_batches, n_runs = 0.8, 200, 50, 2000
    rng = np.random.default_rng(9)
    bs = BatchStatistics((n_runs,), batch_length=length, realisation_axis=None)
    bs.update(ar1(phi, length * n_batches, n_runs, rng))
    r = bs.result()

    cov = 2 * batch_mean_covariance(phi**2, length, n_batches)
    expected_se2 = (np.trace(cov) - cov.sum() / n_batches) / (n_batches * (n_batches - 1))
    se2 = r["variance_stderr"] ** 2
    assert abs(se2.mean() - expected_se2) < 4 * se2.std(ddof=1) / n_runs**0.5

    v = r["variance"]
    rel_se = ((stats.kurtosis(v) + 2) / n_runs) ** 0.5
    assert abs(se2.mean() / v.var(ddof=1) - 1) < 4 * rel_se


def test_update_split_and_merge_across_jobs_are_consistent():
    """Irregular updates equal one update; merging two jobs equals one job over both."""
    rng = np.random.default_rng(10)
    x = rng.standard_normal((1000, 6, 3))
    one = BatchStatistics((6, 3), batch_length=100)
    one.update(x)
    split = BatchStatistics((6, 3), batch_length=100)
    for piece in np.array_split(x, [1, 99, 250, 999]):
        split.update(piece)
    a, b = one.result(), split.result()
    for key in a:
        np.testing.assert_allclose(b[key], a[key], rtol=1e-12, atol=1e-15)

    job1, job2 = BatchStatistics((3, 3), 100), BatchStatistics((3, 3), 100)
    job1.update(x[:, :3])
    job2.update(x[:, 3:])
    merged = job1.merge(job2).result()
    for key in a:
        np.testing.assert_allclose(merged[key], a[key], rtol=1e-12, atol=1e-15)


def test_from_sums_about_a_centre_equals_two_pass():
    """Sums about a nearby centre, shifted exactly, give the two-pass moments."""
    rng = np.random.default_rng(11)
    x = 1e3 + 0.01 * rng.standard_gamma(2.0, size=(500, 4, 3))
    centre = x[0]  # within a few σ of the mean
    d = x - centre
    acc = MomentAccumulator.from_sums(500, centre, *(np.sum(d**p, axis=0) for p in (1, 2, 3, 4)))
    ref = MomentAccumulator.from_block(x)
    np.testing.assert_allclose(acc.mean, ref.mean, rtol=1e-15)
    for name in ("m2", "m3", "m4"):
        np.testing.assert_allclose(getattr(acc, name), getattr(ref, name), rtol=1e-9)
    with pytest.raises(ValueError, match="count"):
        MomentAccumulator.from_sums(0, centre, d[0], d[0], d[0], d[0])


def test_add_batch_equals_update():
    """Batches reduced elsewhere (finished ones, then an unfinished one) equal update()."""
    rng = np.random.default_rng(12)
    x = rng.standard_normal((1050, 5, 2))
    ref = BatchStatistics((5, 2), batch_length=100, realisation_axis=1)
    ref.update(x)
    got = BatchStatistics((5, 2), batch_length=100, realisation_axis=1)
    for start in range(0, 1050, 100):
        got.add_batch(MomentAccumulator.from_block(x[start : start + 100]))
    a, b = ref.result(), got.result()
    assert b["n_batches"] == a["n_batches"] == 20  # 10 batches x 2 realisations
    for key in a:
        np.testing.assert_allclose(b[key], a[key], rtol=1e-11, atol=1e-15)
    with pytest.raises(ValueError, match="unfinished batch"):
        got.add_batch(MomentAccumulator.from_block(x[:100]))
    with pytest.raises(ValueError, match="shape"):
        ref.add_batch(MomentAccumulator.from_block(x[:100, :3]))
    with pytest.raises(ValueError, match="count"):
        BatchStatistics((5, 2), 10).add_batch(MomentAccumulator.from_block(x[:11]))


def test_batch_statistics_validation():
    """Bad layouts are refused with the parameter's name."""
    with pytest.raises(ValueError, match="batch_length"):
        BatchStatistics((3,), batch_length=1)
    with pytest.raises(ValueError, match="realisation_axis"):
        BatchStatistics((3,), batch_length=10, realisation_axis=2)
    bs = BatchStatistics((3,), batch_length=10)
    with pytest.raises(ValueError, match="block must have shape"):
        bs.update(np.zeros((5, 4)))
    r = bs.result()
    assert np.isnan(r["mean_stderr"])


def test_error_bars_of_correlated_non_gaussian_series():
    """Lévy-driven OU noise (a3 = 0.6, a4 = 1.2, dt = τ0/10): the batch-means error bars
    of all four statistics match their run-to-run spread over 200 independent runs of
    6,400 τ0, in batches of 40 τ0 (batch-means bias ≈ −2τ0/L ≈ −5% for the mean, less for
    the others; tolerance: 4 relative standard errors √((κ4/κ2² + 2)/M) of the spread,
    ~40%). Runs of only 400 τ0 would show the linearisation's small-sample deficit for the
    kurtosis (stderr² ~20% low, see BatchStatistics). Pooled over the runs, a3 and a4
    agree with the exact values within 4 pooled standard errors.
    """
    from gridnoise.noise import LevyNoise

    noise = LevyNoise(sigma=1.0, skewness=0.6, kurtosis=1.2, tau0=1.0)
    n_runs, dt = 200, 0.1
    rng = np.random.default_rng(11)
    state = noise.initial_state(n_runs, rng)
    per_run = BatchStatistics((n_runs,), batch_length=400, realisation_axis=None)
    pooled = BatchStatistics((n_runs,), batch_length=400)
    for _ in range(32):
        _, end, state = noise.sample_block(state, 2000, dt, rng)
        per_run.update(end)
        pooled.update(end)
    r = per_run.result()
    for name in ("mean", "variance", "skewness", "kurtosis"):
        values = r[name]
        rel_se = ((stats.kurtosis(values) + 2) / n_runs) ** 0.5
        ratio = np.mean(r[f"{name}_stderr"] ** 2) / values.var(ddof=1)
        assert abs(ratio - 1) < 4 * rel_se, (name, ratio, rel_se)
    p = pooled.result()
    assert abs(p["skewness"] - 0.6) < 4 * p["skewness_stderr"]
    assert abs(p["kurtosis"] - 1.2) < 4 * p["kurtosis_stderr"]
