"""Feed-in noise processes: stationary laws, correlations and step averages (gridnoise.noise).

Standard errors: the R streams are split into G = 40 groups of independent streams;
each group gives an estimate from all its samples, and the error of the estimate from
all streams is std(group estimates)/√G. Each stream runs ≥ 40 τ0, so group estimates
are not biased by the time correlation beyond O(1/(R T/τ0)), far below the errors.
Tolerance: 4 standard errors (fixed seeds).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gridnoise.noise import LevyNoise, LognormalNoise, NoiseKind, make_noise, xi_cumulants

N_STREAMS = 2000
N_GROUPS = 40
TOL = 4.0


def cumulants(x: np.ndarray) -> np.ndarray:
    """Plug-in κ2, κ3, κ4 of all entries of x."""
    d = x - x.mean()
    m2, m3, m4 = (np.mean(d**p) for p in (2, 3, 4))
    return np.array([m2, m3, m4 - 3 * m2**2])


def standardized(x: np.ndarray) -> np.ndarray:
    """Plug-in skewness and excess kurtosis of all entries of x."""
    k2, k3, k4 = cumulants(x)
    return np.array([k3 / k2**1.5, k4 / k2**2])


def estimate(x: np.ndarray, statistic) -> tuple[np.ndarray, np.ndarray]:
    """statistic over all streams (axis 1 of x) and its standard error from stream groups."""
    groups = np.array_split(np.arange(x.shape[1]), N_GROUPS)
    per_group = np.array([statistic(x[:, g]) for g in groups])
    return statistic(x), per_group.std(axis=0, ddof=1) / math.sqrt(N_GROUPS)


def assert_within(x: np.ndarray, statistic, exact) -> None:
    value, se = estimate(x, statistic)
    exact = np.asarray(exact, dtype=float)
    assert np.all(np.abs(value - exact) < TOL * se), (value, exact, se)


def stationary_run(noise, dt: float, n_steps: int, seed: int, burn_in: float = 0.0):
    """(avg, end) of N_STREAMS streams, after a burn-in of ``burn_in`` τ0."""
    rng = np.random.default_rng(seed)
    state = noise.initial_state(N_STREAMS, rng)
    if burn_in:
        _, _, state = noise.sample_block(state, math.ceil(burn_in * noise.tau0 / dt), dt, rng)
    avg, end, _ = noise.sample_block(state, n_steps, dt, rng)
    return avg, end


def lagged_covariance(lag: int):
    def statistic(x: np.ndarray) -> float:
        return np.mean(x[lag:] * x[: x.shape[0] - lag]) if lag else np.mean(x * x)

    return statistic


def exact(noise, dt, average=False) -> list[float]:
    k = noise.step_average_cumulants(dt) if average else noise.stationary_cumulants(dt)
    return [k[2], k[3], k[4]]


LEVY = LevyNoise(sigma=0.3, skewness=0.6, kurtosis=1.2, tau0=2.0)


@pytest.mark.parametrize("dt", [0.2, 3.0])  # dt/τ0 = 0.1 and 1.5
def test_levy_stationary_cumulants_and_dt_independence(dt):
    """κ2, κ3, κ4 of δP are σ², a3 σ³, a4 σ⁴ at every dt (and a3, a4 do not move with dt).

    The initial state is the stationary draw, so there is no burn-in.
    """
    avg, end = stationary_run(LEVY, dt, n_steps=math.ceil(40 * LEVY.tau0 / dt), seed=11)
    assert_within(end, cumulants, exact(LEVY, dt))
    assert_within(end, standardized, [0.6, 1.2])
    assert LEVY.standardized(dt) == pytest.approx((0.6, 1.2), rel=1e-12)


@pytest.mark.parametrize("dt", [0.2, 3.0])
def test_levy_step_average_cumulants(dt):
    """The held value is the exact step average: κ_p = c_p τ0 ε^{−p}[(1 − ρ)^p/p + F_p(ε)].

    At dt/τ0 = 1.5 these differ from the point values by a factor 0.6 (κ2) to 0.2 (κ4),
    so holding the end point instead would fail this test.
    """
    avg, _ = stationary_run(LEVY, dt, n_steps=math.ceil(40 * LEVY.tau0 / dt), seed=12)
    assert_within(avg, cumulants, exact(LEVY, dt, average=True))


def test_levy_step_average_closed_form_limits():
    """κ_p(avg) → κ_p(δP) for dt ≪ τ0, → c_p τ0^p dt^{1−p} for dt ≫ τ0 (white noise);
    Var(avg) = 2σ²(ε − 1 + ρ)/ε², the double step average of σ² e^{−|t−t'|/τ0}."""
    c = LEVY.rates
    point = LEVY.stationary_cumulants(1.0)
    small = LEVY.step_average_cumulants(1e-7 * LEVY.tau0)
    large = LEVY.step_average_cumulants(1e6 * LEVY.tau0)
    for p in (2, 3, 4):
        assert small[p] == pytest.approx(point[p], rel=1e-6)
        assert large[p] == pytest.approx(
            c[p] * LEVY.tau0**p * (1e6 * LEVY.tau0) ** (1 - p), rel=1e-5
        )
    for eps in (1e-4, 0.3, 1.0, 7.0):
        # ε − 1 + e^{−ε}, by its series where the closed form cancels
        excess = (
            eps + math.expm1(-eps)
            if eps > 0.1
            else sum((-eps) ** n / math.factorial(n) for n in range(2, 12))
        )
        var = 2 * LEVY.sigma**2 * excess / eps**2
        assert LEVY.step_average_cumulants(eps * LEVY.tau0)[2] == pytest.approx(var, rel=1e-11)


def test_levy_autocovariance_and_cross_covariance():
    """Cov(end_j, end_{j+k}) = σ² e^{−k dt/τ0}; Cov(avg_k, δP at either end of step k)
    = σ² (1 − ρ)/ε, the step average of the autocovariance (tests the joint sampling)."""
    dt = 0.4
    avg, end = stationary_run(LEVY, dt, n_steps=200, seed=13)
    for lag in (1, 5, 10, 20):
        assert_within(end, lagged_covariance(lag), LEVY.autocovariance(lag, dt))
    eps = dt / LEVY.tau0
    cross = LEVY.sigma**2 * (-math.expm1(-eps)) / eps
    both = np.concatenate([avg, end], axis=0)
    n = avg.shape[0]
    assert_within(both, lambda x: np.mean(x[: x.shape[0] // 2] * x[x.shape[0] // 2 :]), cross)
    start = np.concatenate([avg[1:], end[:-1]], axis=0)  # avg_k with δP at the start of k
    assert_within(start, lambda x: np.mean(x[: n - 1] * x[n - 1 :]), cross)


def test_levy_steps_aggregate():
    """Law of the step average is additive: two half steps averaged = one full step.

    (avg, end) over dt = 2h compared with ((avg_{2k} + avg_{2k+1})/2, end_{2k+1}) over h:
    κ2, κ3, κ4 of the average and Cov(avg, end) agree within the combined errors.
    """
    noise = LevyNoise(sigma=1.0, skewness=-0.8, kurtosis=1.0, tau0=1.0, gaussian_fraction=0.2)
    h = 0.5
    avg_h, end_h = stationary_run(noise, h, n_steps=200, seed=14)
    avg_2h, end_2h = stationary_run(noise, 2 * h, n_steps=100, seed=15)
    fine = [0.5 * (avg_h[0::2] + avg_h[1::2]), end_h[1::2]]
    coarse = [avg_2h, end_2h]

    def summary(pair_stacked: np.ndarray) -> np.ndarray:
        half = pair_stacked.shape[0] // 2
        a, e = pair_stacked[:half], pair_stacked[half:]
        return np.concatenate([cumulants(a), [np.mean(a * e)]])

    v1, s1 = estimate(np.concatenate(fine), summary)
    v2, s2 = estimate(np.concatenate(coarse), summary)
    assert np.all(np.abs(v1 - v2) < TOL * np.hypot(s1, s2)), (v1, v2, s1, s2)


@pytest.mark.parametrize(
    ("skewness", "kurtosis", "gaussian_fraction"),
    [
        (-0.15, 0.4, 0.0),  # the paper's long-τ0 values (Fig. 3)
        (0.4, 0.18, 0.0),  # on the bound a3² = (8/9) a4: one-sided jumps only
        (0.5, 2.0, 0.6),  # a Brownian share
    ],
)
def test_levy_reachable_region(skewness, kurtosis, gaussian_fraction):
    """Across the region a3² <= (8/9) a4 (1 − w0) the stationary law has the asked a3, a4."""
    noise = LevyNoise(0.05, skewness, kurtosis, tau0=0.5, gaussian_fraction=gaussian_fraction)
    _, end = stationary_run(noise, 0.1, n_steps=200, seed=16)
    assert_within(end, standardized, [skewness, kurtosis])
    assert_within(end, cumulants, exact(noise, 0.1))


def test_levy_driver_closed_form():
    """The driver reproduces the rates: c2 = g + λH², c3 = λH³(2p₊−1), c4 = λH⁴; c_p τ0/p."""
    for noise in (LEVY, LevyNoise(0.1, -0.3, 0.5, 7.0, gaussian_fraction=0.3)):
        lam, h, up = noise.jump_rate, noise.jump_size, noise.up_probability
        rates = noise.rates
        assert noise.gaussian_rate + lam * h**2 == pytest.approx(rates[2], rel=1e-13)
        assert lam * h**3 * (2 * up - 1) == pytest.approx(rates[3], rel=1e-13)
        assert lam * h**4 == pytest.approx(rates[4], rel=1e-13)
        assert noise.drift == pytest.approx(-lam * h * (2 * up - 1), rel=1e-13)
        assert rates[2] * noise.tau0 / 2 == pytest.approx(noise.sigma**2, rel=1e-13)


def test_levy_gaussian_case():
    """a3 = a4 = 0 is the Gaussian OU process: no jumps, Brownian rate 2σ²/τ0, zero κ3, κ4."""
    noise = LevyNoise(sigma=2.0, skewness=0.0, kurtosis=0.0, tau0=1.0)
    assert noise.jump_rate == 0.0 and noise.gaussian_rate == pytest.approx(8.0)
    avg, end = stationary_run(noise, 0.25, n_steps=200, seed=17)
    assert_within(end, cumulants, [4.0, 0.0, 0.0])
    assert_within(avg, cumulants, exact(noise, 0.25, average=True))


def test_levy_bound_is_refused_with_its_statement():
    """Outside the Cauchy–Schwarz region the constructor says which bound fails."""
    with pytest.raises(ValueError, match=r"skewness\*\*2 <= \(8/9\)\*kurtosis"):
        LevyNoise(sigma=1.0, skewness=1.0, kurtosis=1.0, tau0=1.0)
    with pytest.raises(ValueError, match=r"gaussian_fraction"):
        LevyNoise(sigma=1.0, skewness=0.8, kurtosis=1.0, tau0=1.0, gaussian_fraction=0.5)
    with pytest.raises(ValueError, match="kurtosis must be finite and >= 0"):
        LevyNoise(sigma=1.0, skewness=0.0, kurtosis=-0.5, tau0=1.0)
    with pytest.raises(ValueError, match="skewness must be 0 when kurtosis is 0"):
        LevyNoise(sigma=1.0, skewness=0.1, kurtosis=0.0, tau0=1.0)
    with pytest.raises(ValueError, match="sigma"):
        LevyNoise(sigma=0.0, skewness=0.0, kurtosis=0.0, tau0=1.0)
    with pytest.raises(ValueError, match="tau0"):
        LevyNoise(sigma=1.0, skewness=0.0, kurtosis=0.0, tau0=-1.0)


@pytest.mark.parametrize(
    "noise",
    [LEVY, LevyNoise(1.0, 0.0, 0.0, 1.0), LognormalNoise(1.0, 0.5, 0.3, 1.0)],
    ids=["levy", "gaussian", "lognormal"],
)
def test_reproducible_bits(noise):
    """Same state, steps, dt and Generator seed → the same bits; another seed → others."""

    def run(seed):
        rng = np.random.default_rng(seed)
        state = noise.initial_state(64, rng)
        return (state, *noise.sample_block(state, 50, 0.3, rng))

    for a, b in zip(run(5), run(5), strict=True):
        assert np.array_equal(a, b)
    assert not np.array_equal(run(5)[2], run(6)[2])
    out = run(5)
    assert out[1].shape == out[2].shape == (50, 64) and np.array_equal(out[3], out[2][-1])


LOGNORMAL = LognormalNoise(sigma=0.2, log_std=0.5, asymmetry=0.5, tau0=1.0)


@pytest.mark.parametrize(
    ("log_std", "asymmetry"), [(0.5, 0.5), (0.8, -0.9), (0.3, 0.0), (1.0, 1.0), (1e-3, 1.0)]
)
def test_xi_cumulants_closed_form(log_std, asymmetry):
    """κ3(ξ), κ4(ξ) from the raw moments E[(S e^{gZ})^n] = e^{n²g²/2} b^{n mod 2};
    and for b = 1 the log-normal's (w + 2)√(w − 1), w⁴ + 2w³ + 3w² − 6 (stable at g = 1e-3)."""
    k3, k4 = xi_cumulants(log_std, asymmetry)
    if asymmetry == 1.0:
        w = math.exp(log_std**2)
        u = math.expm1(log_std**2)
        assert k3 == pytest.approx((w + 2) * math.sqrt(u), rel=1e-12)
        assert k4 == pytest.approx(u * (w**3 + 3 * w**2 + 6 * w + 6), rel=1e-12)
    if log_std >= 0.1:
        raw = [math.exp(n * n * log_std**2 / 2) * asymmetry ** (n % 2) for n in range(5)]
        mu = raw[1]
        central = [
            sum(math.comb(n, j) * raw[j] * (-mu) ** (n - j) for j in range(n + 1)) for n in range(5)
        ]
        assert k3 == pytest.approx(central[3] / central[2] ** 1.5, rel=1e-10, abs=1e-12)
        assert k4 == pytest.approx(central[4] / central[2] ** 2 - 3, rel=1e-10)


def test_xi_samples_are_standardized():
    """ξ has mean 0, variance 1 and the closed-form κ3, κ4 (10⁶ i.i.d. draws)."""
    rng = np.random.default_rng(21)
    xi = LOGNORMAL.sample_xi((500, N_STREAMS), rng)
    k3, k4 = LOGNORMAL.xi_cumulants
    assert_within(xi, np.mean, 0.0)
    assert_within(xi, cumulants, [1.0, k3, k4])


@pytest.mark.parametrize("dt", [0.1, 1.0])  # dt/τ0 = 0.1 and 1: a3 moves by a factor 2.8
def test_lognormal_stationary_cumulants_depend_on_dt(dt):
    """κ_p(δP) = σ^p (1 − ρ²)^{p/2} κ_p(ξ)/(1 − ρ^p): the samples follow the dt dependence."""
    avg, end = stationary_run(LOGNORMAL, dt, n_steps=math.ceil(40 / dt), seed=22, burn_in=20.0)
    assert_within(end, cumulants, exact(LOGNORMAL, dt))
    a3, a4 = LOGNORMAL.standardized(dt)
    assert_within(end, standardized, [a3, a4])
    np.testing.assert_array_equal(avg[1:], end[:-1])  # the held value is δP_k (paper's scheme)


def test_lognormal_standardized_scaling():
    """a3 ≈ (2√2/3) κ3(ξ) (dt/τ0)^{1/2} and a4 ≈ κ4(ξ) dt/τ0 as dt → 0."""
    k3, k4 = LOGNORMAL.xi_cumulants
    for eps in (1e-6, 1e-4):
        a3, a4 = LOGNORMAL.standardized(eps * LOGNORMAL.tau0)
        assert a3 == pytest.approx(2 * math.sqrt(2) / 3 * k3 * math.sqrt(eps), rel=2 * eps)
        assert a4 == pytest.approx(k4 * eps, rel=2 * eps)


def test_lognormal_autocovariance():
    """Cov(δP_j, δP_{j+k}) = σ² ρ^k of the discrete OU recursion."""
    dt = 0.1
    _, end = stationary_run(LOGNORMAL, dt, n_steps=400, seed=23, burn_in=20.0)
    for lag in (1, 5, 10, 20):
        assert_within(end, lagged_covariance(lag), LOGNORMAL.autocovariance(lag, dt))


def test_lognormal_validation_and_factory():
    """Parameter ranges are enforced by name; make_noise maps config names to classes."""
    with pytest.raises(ValueError, match="asymmetry"):
        LognormalNoise(sigma=1.0, log_std=0.5, asymmetry=1.5, tau0=1.0)
    with pytest.raises(ValueError, match="log_std"):
        LognormalNoise(sigma=1.0, log_std=0.0, asymmetry=0.5, tau0=1.0)
    with pytest.raises(ValueError, match="dt"):
        LOGNORMAL.stationary_cumulants(0.0)
    with pytest.raises(ValueError, match="levy, lognormal"):
        make_noise("gauss", sigma=1.0)
    noise = make_noise(NoiseKind.LOGNORMAL, sigma=0.2, log_std=0.5, asymmetry=0.5, tau0=1.0)
    assert noise == LOGNORMAL
    assert LOGNORMAL.innovation_scale(0.1) == pytest.approx(
        0.2 * math.sqrt((1 - math.exp(-0.2)) / 0.1)
    )


def test_levy_initial_state_is_stationary():
    """The initial draw alone (10⁵ independent streams) has the stationary κ2..κ4."""
    rng = np.random.default_rng(24)
    noise = LevyNoise(sigma=1.0, skewness=0.9, kurtosis=1.5, tau0=3.0)
    x = noise.initial_state(100_000, rng)[None, :]
    assert_within(x.reshape(50, -1), cumulants, exact(noise, 1.0))


@pytest.mark.parametrize(("dt", "skewness", "kurtosis"), [(0.001, -0.15, 0.4), (0.5, -1.4, 18.9)])
def test_lognormal_matching_reproduces_the_papers_values(dt, skewness, kurtosis):
    """matching() finds (g, b) whose δP has the paper's a3, a4 (Fig. 3) at dt/τ0 = 1e-3, 0.5."""
    noise = LognormalNoise.matching(0.1, skewness, kurtosis, tau0=1.0, dt=dt)
    assert noise.standardized(dt) == pytest.approx((skewness, kurtosis), rel=1e-8)
    assert noise.log_std > 0.5  # the log-normal branch, not the biased coin
    # a4 < a3² − 2 violates Pearson's bound for ξ, so no law at all reaches it
    with pytest.raises(ValueError, match="no log-normal innovation"):
        LognormalNoise.matching(0.1, 5.0, 0.1, tau0=1.0, dt=dt)


@pytest.mark.parametrize(
    ("noise", "dt", "lag"), [(LEVY, 0.2, 5), (LOGNORMAL, 0.5, 2)], ids=["levy", "lognormal"]
)
def test_three_time_cumulant_structure(noise, dt, lag):
    """κ(δP_j, δP_j, δP_{j+k}) = κ3 e^{−k dt/τ0} and κ(δP_j, δP_{j+k}, δP_{j+k}) = κ3 e^{−2k dt/τ0}:
    the structure (c3 τ0/3) exp(−Σ(t_i − t_min)/τ0) of an OU process with independent
    increments. The paper's ansatz `eq:3pcorr` would give e^{−2k dt/τ0} for both, which
    these samples exclude by > 9 standard errors (e^{−k dt/τ0} = 0.61 and 0.37 here)."""
    _, end = stationary_run(
        noise, dt, n_steps=math.ceil(40 * noise.tau0 / dt), seed=25, burn_in=20.0
    )
    k3 = noise.stationary_cumulants(dt)[3]
    decay = math.exp(-lag * dt / noise.tau0)
    n = end.shape[0] - lag

    def early_twice(x):
        return np.mean(x[:n] ** 2 * x[lag:])

    def late_twice(x):
        return np.mean(x[:n] * x[lag:] ** 2)

    assert_within(end, early_twice, k3 * decay)
    assert_within(end, late_twice, k3 * decay**2)
