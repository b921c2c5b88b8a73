"""Exact stationary cumulants: independent references (Lyapunov, expm), limits, routes."""

from __future__ import annotations

import doctest
from decimal import Decimal, getcontext

import numpy as np
import pytest
import scipy.linalg
from theory_helpers import A3, A4, SIGMA, augmented, levy_rates, random_laplacian

import gridnoise.theory as th
from gridnoise.theory import _exact, _expdd


def augmented_system(L, m, d, sources, tau0):
    """First-order system in (theta, omega of inertial nodes, delta P of each source)."""
    A, _ = augmented(L, m, d, sources, tau0)
    n = L.shape[0]
    C = np.zeros((n, A.shape[0]))
    C[:, :n] = np.eye(n) - 1.0 / n  # angles relative to the network mean
    return A, C


def lyapunov_variance(L, m, d, sources, tau0, c2):
    """kappa_2 from A S + S A^T + B B^T = 0, the zero mode shifted to -1 (C kills it)."""
    A, C = augmented_system(L, m, d, sources, tau0)
    n, size = L.shape[0], A.shape[0]
    v0 = np.zeros(size)
    v0[:n] = 1.0
    w0 = scipy.linalg.null_space(A.T)[:, 0]
    shifted = A - np.outer(v0, w0 / (w0 @ v0))
    out = np.zeros(n)
    for j in range(len(sources)):
        B = np.zeros((size, 1))
        B[size - len(sources) + j] = 1.0
        S = scipy.linalg.solve_continuous_lyapunov(shifted, -B @ B.T)
        out += c2 * np.diag(C @ S @ C.T)
    return out


def expm_cumulants(L, m, d, sources, tau0, rates, t_end, panels=300):
    """sum_s c_p int h^p, h(t) = C expm(A t) B at composite Gauss-Legendre nodes."""
    A, C = augmented_system(L, m, d, sources, tau0)
    x, w = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(0.0, t_end, panels + 1)
    half = 0.5 * np.diff(edges)
    t = ((edges[:-1] + half)[:, None] + half[:, None] * x).ravel()
    wt = (half[:, None] * w).ravel()
    step = scipy.linalg.expm(A * (t[1] - t[0]))
    del step
    out = {p: np.zeros(L.shape[0]) for p in rates}
    props = np.array([scipy.linalg.expm(A * tk) for tk in t])  # (n_t, size, size)
    for j in range(len(sources)):
        h = props[:, :, A.shape[0] - len(sources) + j] @ C.T  # (n_t, N)
        for p, c in rates.items():
            out[p] += c * (wt @ h**p)
    return out


ROUTES = {
    "kuramoto, uniform d": lambda rng, n: (np.zeros(n), np.full(n, 0.8)),
    "m = 0, non-uniform d": lambda rng, n: (np.zeros(n), rng.uniform(0.3, 2.0, n)),
    "homogeneous inertia": lambda rng, n: (np.full(n, 0.5), np.full(n, 0.4)),
    "uniform m/d": lambda rng, n: (0.7 * (d := rng.uniform(0.3, 2.0, n)), d),
    "mixed (state space)": lambda rng, n: (
        np.where(np.arange(n) % 2 == 0, rng.uniform(0.2, 1.0, n), 0.0),
        rng.uniform(0.3, 2.0, n),
    ),
}


@pytest.mark.parametrize("route", list(ROUTES))
@pytest.mark.parametrize("tau0", [0.3, 3.0])
def test_variance_equals_lyapunov_solution(route, tau0):
    """kappa_2 of every route equals the covariance of an independent Lyapunov solve."""
    rng = np.random.default_rng(11)
    L = random_laplacian(11, 6)
    m, d = ROUTES[route](rng, 6)
    rates = levy_rates(tau0)
    got = th.stationary_cumulants(L, m, d, [1, 4], tau0, rates, orders=(2,), tol=1e-12)[2]
    ref = lyapunov_variance(L, m, d, [1, 4], tau0, rates[2])
    np.testing.assert_allclose(got, ref, rtol=1e-10)


@pytest.mark.parametrize(
    "route", ["kuramoto, uniform d", "homogeneous inertia", "mixed (state space)"]
)
def test_higher_cumulants_equal_expm_quadrature(route):
    """kappa_3, kappa_4 equal a brute-force quadrature of h^p with h = C expm(A t) B."""
    rng = np.random.default_rng(12)
    L = random_laplacian(12, 5)
    m, d = ROUTES[route](rng, 5)
    tau0 = 0.7
    rates = levy_rates(tau0)
    got = th.stationary_cumulants(L, m, d, [2], tau0, rates, tol=1e-12)
    ref = expm_cumulants(L, m, d, [2], tau0, rates, t_end=50.0, panels=150)
    for p in (2, 3, 4):
        np.testing.assert_allclose(got[p], ref[p], rtol=1e-9, atol=1e-12 * np.abs(ref[p]).max())


@pytest.mark.parametrize("m", [0.0, 0.6])
def test_state_space_route_equals_modal_route_for_uniform_parameters(m):
    """With uniform m, d the general eigendecomposition reproduces the closed-form modes."""
    L = random_laplacian(13, 7)
    d = 0.45
    n = L.shape[0]
    system = th.state_space_modes(L, np.full(n, m), np.full(n, d))
    for tau0 in (0.2, 5.0):
        modal = th.stationary_cumulants(L, m, d, [0, 3], tau0, levy_rates(tau0), tol=1e-12)
        state = th.stationary_cumulants(
            L, m, d, [0, 3], tau0, levy_rates(tau0), system=system, tol=1e-12
        )
        for p in (2, 3, 4):
            np.testing.assert_allclose(
                state[p], modal[p], rtol=1e-9, atol=1e-12 * np.abs(modal[p]).max()
            )


def test_long_correlation_time_gives_green_function_powers():
    """tau0 -> inf: kappa_p -> a_p sigma^p G_1^p (paper eq_moments), for any inertia.

    The finite-tau0 values converge like 1/tau0; tau0 = inf returns the limit itself.
    """
    L = random_laplacian(14, 7)
    n = L.shape[0]
    rng = np.random.default_rng(14)
    m = np.where(rng.uniform(size=n) < 0.5, rng.uniform(0.1, 1.0, n), 0.0)
    stationary = {2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    limit = {p: th.eq_moments(L, 3, SIGMA, a, p) for p, a in ((2, 1.0), (3, A3), (4, A4))}
    at_inf = th.stationary_cumulants(L, m, 0.5, 3, np.inf, source_cumulants=stationary)
    errors = []
    for tau0 in (1e3, 1e4):
        k = th.stationary_cumulants(L, m, 0.5, 3, tau0, source_cumulants=stationary)
        errors.append(
            max(np.abs(k[p] - limit[p]).max() / np.abs(limit[p]).max() for p in (2, 3, 4))
        )
    for p in (2, 3, 4):
        np.testing.assert_allclose(at_inf[p], limit[p], rtol=1e-12, atol=1e-15)
    assert errors[1] < 1e-2 and errors[0] / errors[1] == pytest.approx(10.0, rel=0.05)


def test_short_correlation_time_gives_p_particle_green_functions():
    """tau0 -> 0, m = 0: kappa_p -> p a_p sigma^p tau0^(p-1) d^(1-p) G_p, error O(tau0)."""
    L = random_laplacian(15, 7)
    d = 0.6
    modes = th.laplacian_modes(L)
    errors = {}
    for tau0 in (1e-4, 1e-5):
        k = th.stationary_cumulants(L, 0.0, d, 2, tau0, levy_rates(tau0), modes=modes)
        for p, a in ((2, 1.0), (3, A3), (4, A4)):
            lim = th.short_tau_cumulant(modes, 2, SIGMA, a, p, tau0, d)
            errors[tau0, p] = np.abs(k[p] - lim).max() / np.abs(lim).max()
    for p in (2, 3, 4):
        assert errors[1e-5, p] < 1e-3
        assert errors[1e-4, p] / errors[1e-5, p] == pytest.approx(10.0, rel=0.05)


def test_inhomogeneous_damping_long_tau_uses_damped_green_function():
    """tau0 -> inf with non-uniform d: G~_1 = L^+(e_s - d/sum d), not G_1 (the drift)."""
    L = random_laplacian(16, 6)
    n = L.shape[0]
    rng = np.random.default_rng(16)
    d = rng.uniform(0.2, 2.0, n)
    m = np.where(np.arange(n) < 3, 0.4, 0.0)
    stationary = {2: SIGMA**2, 3: A3 * SIGMA**3}
    g = th.damped_green_function(L, d, [4])[0]
    from gridnoise.network import LaplacianSolver

    reused = th.damped_green_function(L, d, [4], solve=LaplacianSolver(L).apply)[0]
    np.testing.assert_allclose(reused, g, atol=1e-12 * np.abs(g).max())
    k = th.stationary_cumulants(L, m, d, 4, 1e5, source_cumulants=stationary, orders=(2, 3))
    np.testing.assert_allclose(k[2], SIGMA**2 * g**2, rtol=1e-3)
    np.testing.assert_allclose(
        k[3], A3 * SIGMA**3 * g**3, rtol=1e-3, atol=1e-6 * np.abs(g**3).max()
    )
    g1 = th.green_function(L, 4, 1)
    assert np.abs(g - g1).max() > 0.05 * np.abs(g1).max()


def test_sources_add_independently_and_rates_may_differ_per_source():
    """kappa_p(sources a, b) = kappa_p(a) + kappa_p(b); per-source rates are honoured."""
    L = random_laplacian(17, 6)
    tau0, m, d = 0.8, 0.3, 0.5
    rates = levy_rates(tau0)
    both = th.stationary_cumulants(L, m, d, [1, 5], tau0, {p: [c, 2 * c] for p, c in rates.items()})
    one = th.stationary_cumulants(L, m, d, 1, tau0, rates)
    five = th.stationary_cumulants(L, m, d, 5, tau0, rates)
    for p in (2, 3, 4):
        np.testing.assert_allclose(both[p], one[p] + 2 * five[p], rtol=1e-10)


def test_standardized_long_tau_cumulants_carry_the_source_statistics():
    """At tau0 = inf skewness = a3 sign(G_1), kurtosis = a4 everywhere (paper Sec. III C)."""
    L = random_laplacian(18, 8)
    k = th.stationary_cumulants(
        L, 0.5, 0.5, 0, np.inf, source_cumulants={2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    )
    var, skew, kurt = th.standardize(k)
    g1 = th.green_function(L, 0, 1)
    np.testing.assert_allclose(var, (SIGMA * g1) ** 2, rtol=1e-12)
    np.testing.assert_allclose(skew, A3 * np.sign(g1), rtol=1e-12)
    np.testing.assert_allclose(kurt, A4, rtol=1e-12)


def test_tolerance_is_honest_at_each_node():
    """The node-relative error stays within ~10 tol of a tight reference, for each route."""
    rng = np.random.default_rng(19)
    L = random_laplacian(19, 8, spread=1.5)
    for route in ("kuramoto, uniform d", "homogeneous inertia", "mixed (state space)"):
        m, d = ROUTES[route](rng, 8)
        tight = th.stationary_cumulants(L, m, d, 0, 0.5, levy_rates(0.5), tol=1e-13)
        for tol in (1e-5, 1e-8):
            loose = th.stationary_cumulants(L, m, d, 0, 0.5, levy_rates(0.5), tol=tol)
            for p in (2, 4):
                assert np.all(np.abs(loose[p] - tight[p]) <= 10 * tol * np.abs(tight[p]))


def test_resonance_and_critical_damping_are_exact():
    """tau0 = d/lambda_k (OU pole on a mode) and d^2 = 4 m lambda_k (double pole).

    Both make the partial fractions singular; the divided differences must stay exact
    (checked against the Lyapunov solution).
    """
    L = random_laplacian(20, 6)
    lam = np.linalg.eigvalsh(L)
    n, d = L.shape[0], 0.5
    tau0 = d / lam[3]
    k = th.stationary_cumulants(L, 0.0, d, 1, tau0, levy_rates(tau0), orders=(2,), tol=1e-12)
    ref = lyapunov_variance(L, np.zeros(n), np.full(n, d), [1], tau0, levy_rates(tau0)[2])
    np.testing.assert_allclose(k[2], ref, rtol=1e-10)
    m = d**2 / (4.0 * lam[2])
    for tau0 in (0.5, 2 * m / d):  # generic, and OU pole on the double pole too
        k = th.stationary_cumulants(L, m, d, 1, tau0, levy_rates(tau0), orders=(2,), tol=1e-12)
        ref = lyapunov_variance(L, np.full(n, m), np.full(n, d), [1], tau0, levy_rates(tau0)[2])
        np.testing.assert_allclose(k[2], ref, rtol=1e-9)


def test_divided_differences_against_extended_precision():
    """dd2/dd3 of exp at nearly coincident real nodes vs 60-digit Decimal arithmetic."""
    getcontext().prec = 60
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(300):
        a = -rng.uniform(0.0, 5.0)
        gap = 10.0 ** rng.uniform(-12, 1)
        b, c = a - rng.uniform(0, 1) * gap, a - rng.uniform(0, 1) * gap
        t = 10.0 ** rng.uniform(-3, 1.3)
        if len({a, b, c}) < 3:
            continue
        A, B, Cc, T = (Decimal(x) for x in (a, b, c, t))
        fab = ((A * T).exp() - (B * T).exp()) / (A - B)
        fbc = ((B * T).exp() - (Cc * T).exp()) / (B - Cc)
        exact3 = float((fab - fbc) / (A - Cc))
        scale = t * t * np.exp(max(a, b, c) * t)
        worst = max(worst, abs(_expdd.dd3(a, b, c, t).real - exact3) / scale)
        assert abs(_expdd.dd2(a, b, t).real - float(fab)) <= 1e-13 * t * np.exp(max(a, b) * t)
    assert worst < 1e-13


def test_divided_differences_of_conjugate_pairs_match_expm():
    """dd3 at a real node and a conjugate pair equals expm of the bidiagonal 3x3 matrix."""
    rng = np.random.default_rng(22)
    for _ in range(50):
        r0, mu, om, t = (
            -rng.uniform(0, 3),
            rng.uniform(0.1, 3),
            rng.uniform(0.5, 5),
            rng.uniform(0.1, 5),
        )
        p, q = complex(-mu, om), complex(-mu, -om)
        J = np.array([[r0, 1, 0], [0, p, 1], [0, 0, q]], dtype=complex) * t
        J[0, 1] = J[1, 2] = t
        ref = scipy.linalg.expm(J)[0, 2]
        assert abs(_expdd.dd3(r0, p, q, t) - ref) <= 1e-13 * t * t


def test_levy_noise_rates_plug_in_directly():
    """LevyNoise.rates (c_p = p kappa_p / tau0) and its stationary cumulants give the same
    prediction: the noise module's conventions are the engine's."""
    from gridnoise.noise import LevyNoise

    noise = LevyNoise(sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=0.5)
    L = random_laplacian(25, 6)
    by_rates = th.stationary_cumulants(L, 0.2, 0.5, 1, noise.tau0, noise.rates)
    by_kappa = th.stationary_cumulants(
        L, 0.2, 0.5, 1, noise.tau0, source_cumulants=noise.stationary_cumulants(dt=0.01)
    )
    for p in (2, 3, 4):
        np.testing.assert_allclose(by_rates[p], by_kappa[p], rtol=1e-12)
        np.testing.assert_allclose(noise.rates[p], levy_rates(0.5)[p], rtol=1e-12)


def test_cached_eigendecomposition_gives_identical_results():
    """The per-process cache of (L, m, d) -> eigendecomposition changes no bit of the result."""
    L = random_laplacian(24, 6)
    m = np.array([0.4, 0.0, 0.4, 0.0, 0.9, 0.0])
    d = np.full(6, 0.5)
    first = th.stationary_cumulants(L, m, d, 2, 1.5, levy_rates(1.5))
    again = th.stationary_cumulants(L, m, d, 2, 1.5, levy_rates(1.5))
    explicit = th.stationary_cumulants(
        L, m, d, 2, 1.5, levy_rates(1.5), system=th.state_space_modes(L, m, d)
    )
    for p in (2, 3, 4):
        assert np.array_equal(first[p], again[p])
        assert np.array_equal(first[p], explicit[p])


def test_invalid_arguments_are_refused_with_reasons():
    """Exactly one noise description; tau0 = inf needs stationary cumulants; m, d, orders."""
    L = random_laplacian(23, 5)
    with pytest.raises(ValueError, match="exactly one"):
        th.stationary_cumulants(
            L, 0, 1, 0, 1.0, levy_rates(1.0), source_cumulants={2: 1.0, 3: 0, 4: 0}
        )
    with pytest.raises(ValueError, match="source_cumulants"):
        th.stationary_cumulants(L, 0, 1, 0, np.inf, levy_rates(1.0))
    with pytest.raises(ValueError, match="m must be"):
        th.stationary_cumulants(L, -1.0, 1, 0, 1.0, levy_rates(1.0))
    with pytest.raises(ValueError, match="d must be"):
        th.stationary_cumulants(L, 0.0, 0.0, 0, 1.0, levy_rates(1.0))
    with pytest.raises(ValueError, match="lacks orders"):
        th.stationary_cumulants(L, 0.0, 1.0, 0, 1.0, {2: 1.0})
    with pytest.raises(ValueError, match="orders"):
        th.stationary_cumulants(L, 0.0, 1.0, 0, 1.0, levy_rates(1.0), orders=(1, 2))
    with pytest.raises(ValueError, match="tau0"):
        th.stationary_cumulants(L, 0.0, 1.0, 0, 0.0, levy_rates(1.0))


def test_docstring_examples_run():
    """The numpydoc Examples of the exact-cumulant module execute as written."""
    assert doctest.testmod(_exact, raise_on_error=False).failed == 0
