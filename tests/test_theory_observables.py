"""Exact frequency and line-flow theory against an independent state-space computation.

The reference is built from scratch here: the linearised swing equations with the OU
feed-in as extra states, ``x' = A x + B dZ/dt``; every observable is ``X = C x`` (the
frequency row is the angle row of ``A`` itself, so first-order nodes get ``theta'`` from
their equation of motion); the impulse response ``h(t) = C expm(A t) B`` is integrated
to the power p by composite Gauss-Legendre on panels of width ``4/|rho|`` for the fastest
live eigenvalue ``rho`` of A, and the variance is checked against a Lyapunov solve as well.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
import scipy.linalg
from theory_helpers import A3, A4, SIGMA, augmented, levy_rates, random_laplacian

import gridnoise.theory as th
from gridnoise.theory import _exceedance, _functionals

N = 6
SOURCES = [1, 4]  # node 1 first order, node 4 inertial in the mixed profile
TAUS = [0.05, 1.0, 30.0]  # short, intermediate, long (s)


def mixed_profile(n=N, seed=21):
    """Alternating m > 0 / m = 0 nodes, inhomogeneous d."""
    rng = np.random.default_rng(seed)
    m = np.where(np.arange(n) % 2 == 0, rng.uniform(0.2, 1.0, n), 0.0)
    return m, rng.uniform(0.3, 2.0, n)


PROFILES = {
    "mixed m = 0 / m > 0, inhomogeneous d": mixed_profile,
    "m = 0, inhomogeneous d": lambda n=N: (
        np.zeros(n),
        np.random.default_rng(5).uniform(0.3, 2, n),
    ),
    "uniform m/d": lambda n=N: (0.6 * (d := np.random.default_rng(6).uniform(0.3, 2, n)), d),
    "homogeneous m, d": lambda n=N: (np.full(n, 0.5), np.full(n, 0.4)),
}


def lines_of(L):
    """Every branch of L, oriented both ways at random (the orientation is the case's)."""
    i, j = np.nonzero(np.triu(-L, 1))
    flip = np.random.default_rng(3).uniform(size=i.size) < 0.5
    return np.stack([np.where(flip, j, i), np.where(flip, i, j)], axis=1)


def outputs(L, A, kind, lines=None):
    """Output rows C: absolute frequency (Hz), flows (pu), frequency derivative (Hz/s)."""
    n = L.shape[0]
    freq = A[:n] / (2.0 * np.pi)
    if kind == "frequency":
        return freq
    if kind == "frequency_derivative":
        return freq @ A
    C = np.zeros((len(lines), A.shape[0]))
    rows = np.arange(len(lines))
    coef = -L[lines[:, 0], lines[:, 1]]
    C[rows, lines[:, 0]] = coef
    C[rows, lines[:, 1]] = -coef
    return C


def expm_cumulants(A, B, C, rates, orders=(2, 3, 4)):
    """``sum_s c_p int_0^inf (C expm(A t) B_s)^p dt``, composite 20-point Gauss-Legendre.

    Panels of width ``<= 4 / |rho|`` of the fastest eigenvalue ``rho`` of A still alive
    (``exp(Re(rho) t) > e^-40``), doubling as the fast ones die, up to ``45 / slowest``.
    """
    eig = np.linalg.eigvals(A)
    moving = np.abs(eig) > 1e-9
    rate, size = -eig.real, np.abs(eig)
    end = 45.0 / np.min(rate[moving])
    base = 4.0 / np.max(size)
    x, w = np.polynomial.legendre.leggauss(20)
    cache = {}

    def propagators(level):
        if level not in cache:
            width = base * 2.0**level
            local = np.array([C @ scipy.linalg.expm(A * width * 0.5 * (1.0 + xk)) for xk in x])
            cache[level] = width, local, scipy.linalg.expm(A * width)
        return cache[level]

    out = {p: np.zeros(C.shape[0]) for p in orders}
    state, t = B.copy(), 0.0
    while t < end:
        fastest = np.max(size[moving & (rate * t < 40.0)], initial=np.min(size[moving]))
        width, local, step = propagators(max(0, int(np.floor(np.log2(4.0 / fastest / base)))))
        h = local @ state  # (20 nodes, F, S)
        for p in orders:
            out[p] += 0.5 * width * np.einsum("k,kfs,s->f", w, h**p, rates[p])
        state, t = step @ state, t + width
    return out


def lyapunov_variance(A, B, C, c2):
    """``c2 diag(C S C^T)``, ``A S + S A^T + B B^T = 0`` with the zero mode shifted away."""
    null = scipy.linalg.null_space(A)[:, 0]
    left = scipy.linalg.null_space(A.T)[:, 0]
    assert np.allclose(C @ null, 0.0, atol=1e-12), "the observable must not see the rotation"
    shifted = A - np.outer(null, left / (left @ null))
    S = scipy.linalg.solve_continuous_lyapunov(shifted, -B @ B.T)
    return c2 * np.einsum("fi,ij,fj->f", C, S, C)


def theory(kind, L, m, d, tau0, lines, **kw):
    rates = levy_rates(tau0)
    if kind == "frequency":
        return th.frequency_cumulants(L, m, d, SOURCES, tau0, rates, tol=1e-10, **kw)
    return th.flow_cumulants(L, m, d, SOURCES, tau0, lines, rates, tol=1e-10, **kw)


@pytest.mark.parametrize("kind", ["frequency", "flow"])
@pytest.mark.parametrize("tau0", TAUS)
@pytest.mark.parametrize("profile", list(PROFILES))
def test_functional_cumulants_equal_state_space_impulse_responses(profile, tau0, kind):
    """kappa_2..4 of frequencies and flows match C expm(A t) B to 1e-6 relative."""
    L = random_laplacian(21, N)
    m, d = PROFILES[profile]()
    lines = lines_of(L)
    got = theory(kind, L, m, d, tau0, lines)
    A, B = augmented(L, m, d, SOURCES, tau0)
    C = outputs(L, A, kind, lines)
    ref = expm_cumulants(
        A, B, C, {p: np.full(len(SOURCES), c) for p, c in levy_rates(tau0).items()}
    )
    for p in (2, 3, 4):
        np.testing.assert_allclose(got[p], ref[p], rtol=1e-6, atol=1e-9 * np.abs(ref[p]).max())
    var = lyapunov_variance(A, B, C, levy_rates(tau0)[2])
    np.testing.assert_allclose(got[2], var, rtol=1e-6)


@pytest.mark.parametrize("tau0", TAUS)
@pytest.mark.parametrize("profile", list(PROFILES))
def test_frequency_derivative_variance_is_finite_except_at_first_order_sources(profile, tau0):
    """Var(delta f') matches a Lyapunov solve where finite; inf at first-order sources."""
    L = random_laplacian(21, N)
    m, d = PROFILES[profile]()
    got = th.frequency_derivative_variance(L, m, d, SOURCES, tau0, levy_rates(tau0), tol=1e-10)
    A, B = augmented(L, m, d, SOURCES, tau0)
    C_f = outputs(L, A, "frequency")
    jumps = np.any(C_f @ B != 0.0, axis=1)
    assert np.array_equal(jumps, (m == 0) & np.isin(np.arange(N), SOURCES))
    assert np.all(np.isinf(got[jumps])) and np.all(np.isfinite(got[~jumps]))
    ref = lyapunov_variance(A, B, outputs(L, A, "frequency_derivative"), levy_rates(tau0)[2])
    np.testing.assert_allclose(got[~jumps], ref[~jumps], rtol=1e-6)


@pytest.mark.parametrize("reference", ["inertia"])
@pytest.mark.parametrize(
    "profile", ["mixed m = 0 / m > 0, inhomogeneous d", "m = 0, inhomogeneous d"]
)
def test_centre_of_inertia_angles_equal_state_space(profile, reference):
    """angle_reference='inertia': angles minus sum(m theta)/sum(m) (d where sum m = 0)."""
    L = random_laplacian(21, N)
    m, d = PROFILES[profile]()
    tau0 = 1.0
    got = th.stationary_cumulants(
        L, m, d, SOURCES, tau0, levy_rates(tau0), tol=1e-10, angle_reference=reference
    )
    A, B = augmented(L, m, d, SOURCES, tau0)
    w = (m if m.sum() > 0 else d) / (m if m.sum() > 0 else d).sum()
    C = np.zeros((N, A.shape[0]))
    C[:, :N] = np.eye(N) - w[None, :]
    ref = expm_cumulants(A, B, C, {p: np.full(2, c) for p, c in levy_rates(tau0).items()})
    for p in (2, 3, 4):
        np.testing.assert_allclose(got[p], ref[p], rtol=1e-6, atol=1e-9 * np.abs(ref[p]).max())


@pytest.mark.parametrize("case", ["resonance tau0 = m/d", "critical damping"])
def test_second_order_frequency_modes_are_exact_at_coinciding_poles(case):
    """Unsplit modes (tau0 = mu, or a critically damped mode) are exact (the state-space
    eigenvectors are ill-conditioned there, so the reference is expm and Lyapunov)."""
    L = random_laplacian(21, N)
    lam = np.linalg.eigvalsh(L)[1:]
    if case == "resonance tau0 = m/d":
        m, d, tau0 = np.full(N, 0.5), np.full(N, 0.4), 0.5 / 0.4
    else:  # d^2 = 4 m lambda_3 for one mode
        m, d, tau0 = np.full(N, 0.5), np.full(N, np.sqrt(4 * 0.5 * lam[2])), 0.8
    rates = levy_rates(tau0)
    got = th.frequency_cumulants(L, m, d, SOURCES, tau0, rates, tol=1e-10)
    A, B = augmented(L, m, d, SOURCES, tau0)
    ref = expm_cumulants(
        A, B, outputs(L, A, "frequency"), {p: np.full(len(SOURCES), c) for p, c in rates.items()}
    )
    for p in (2, 3, 4):
        np.testing.assert_allclose(got[p], ref[p], rtol=1e-6, atol=1e-9 * np.abs(ref[p]).max())
    dv = th.frequency_derivative_variance(L, m, d, SOURCES, tau0, rates, tol=1e-10)
    dv_ref = lyapunov_variance(A, B, outputs(L, A, "frequency_derivative"), rates[2])
    np.testing.assert_allclose(dv, dv_ref, rtol=1e-6)


def test_mean_reference_is_the_default_bit_for_bit():
    L = random_laplacian(21, N)
    m, d = mixed_profile()
    rates = levy_rates(1.0)
    a = th.stationary_cumulants(L, m, d, SOURCES, 1.0, rates)
    b = th.stationary_cumulants(L, m, d, SOURCES, 1.0, rates, angle_reference="mean")
    for p in a:
        assert np.array_equal(a[p], b[p])


def test_one_source_long_tau_flows_carry_the_noise_statistics_with_the_sign_of_green():
    """tau0 -> inf, one source: standardized flow cumulants -> the feed-in's; the skewness
    has the sign of a3 (G~1_i - G~1_j) (the coupling -L_ij > 0)."""
    L = random_laplacian(21, N)
    m, d = mixed_profile()
    lines = lines_of(L)
    src = 3
    g = th.damped_green_function(L, d, [src])[0]
    sign = np.sign(g[lines[:, 0]] - g[lines[:, 1]])
    kap = {2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    for tau0 in (1e3, 1e5):
        rates = {p: p * k / tau0 for p, k in kap.items()}
        var, skew, kurt = th.standardize(th.flow_cumulants(L, m, d, src, tau0, lines, rates))
        np.testing.assert_allclose(skew, A3 * sign, rtol=50.0 / tau0)
        np.testing.assert_allclose(kurt, A4, rtol=50.0 / tau0)
    limit = th.flow_cumulants(L, m, d, src, np.inf, lines, source_cumulants=kap)
    _, skew_inf, kurt_inf = th.standardize(limit)
    np.testing.assert_allclose(skew_inf, A3 * sign, rtol=1e-12)
    np.testing.assert_allclose(kurt_inf, A4, rtol=1e-12)


def test_quasi_static_frequency_is_the_common_drift():
    """tau0 = inf: every node drifts at delta P / sum d; finite tau0 approaches it as 1/tau0
    (slowest for kappa_4 at the first-order source, whose frequency follows the jumps)."""
    L = random_laplacian(21, N)
    m, d = mixed_profile()
    kap = {2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    limit = th.frequency_cumulants(L, m, d, SOURCES, np.inf, source_cumulants=kap)
    for p in (2, 3, 4):
        np.testing.assert_allclose(limit[p], 2 * kap[p] / (2 * np.pi * d.sum()) ** p)
    gap = {}
    for tau0 in (1e5, 1e6):
        near = th.frequency_cumulants(L, m, d, SOURCES, tau0, source_cumulants=kap)
        gap[tau0] = np.array([near[p] / limit[p] - 1.0 for p in (2, 3, 4)])
    assert np.max(np.abs(gap[1e6])) < 0.02
    np.testing.assert_allclose(gap[1e6] * 1e6, gap[1e5] * 1e5, rtol=0.01, atol=1e-3)


def test_exceedance_formulae():
    """Gaussian tail, Edgeworth correction and Rice rate against direct evaluations."""
    var, u = 0.04, 0.3
    z = u / np.sqrt(var)
    gauss = th.gaussian_exceedance(var, u)
    from scipy import stats

    np.testing.assert_allclose(gauss, 2 * stats.norm.sf(z), rtol=1e-14)
    # Edgeworth: against numerical integration of the Edgeworth density's tails
    g1, g2 = 0.4, 0.8
    x = np.linspace(-12, 12, 40_001)
    he = np.polynomial.hermite_e.hermeval
    dens = stats.norm.pdf(x) * (
        1
        + g1 / 6 * he(x, [0, 0, 0, 1])
        + g2 / 24 * he(x, [0, 0, 0, 0, 1])
        + g1**2 / 72 * he(x, [0, 0, 0, 0, 0, 0, 1])
    )
    tail = np.trapezoid(np.where(np.abs(x) > z, dens, 0.0), x)
    np.testing.assert_allclose(th.edgeworth_exceedance(var, g1, g2, u), tail, rtol=1e-3)
    # Rice: a Gaussian process with Var X = 1, Var X' = (2 pi)^2 crosses 0 once per second
    rate = th.rice_upcrossings(1.0, (2 * np.pi) ** 2, np.array([0.0, 1.0]))
    np.testing.assert_allclose(rate, 3600 * np.exp(-0.5 * np.array([0.0, 1.0])))
    assert np.isnan(th.rice_upcrossings(1.0, np.inf, 0.5))


@pytest.mark.parametrize("shape", [16, 64])
def test_edgeworth_tail_beats_the_gaussian_one_for_a_skewed_distribution(shape):
    """Gamma(k): skewness 2/sqrt(k), excess kurtosis 6/k, exact two-sided tails known."""
    from scipy import stats

    z = np.array([1.5, 2.0, 2.5, 3.0])
    exact = stats.gamma.sf(shape + z * np.sqrt(shape), shape) + stats.gamma.cdf(
        shape - z * np.sqrt(shape), shape
    )
    gauss = th.gaussian_exceedance(1.0, z) / exact - 1.0
    edge = th.edgeworth_exceedance(1.0, 2.0 / np.sqrt(shape), 6.0 / shape, z) / exact - 1.0
    assert np.all(np.abs(edge) < 0.25 * np.abs(gauss)), (gauss, edge)


def test_invalid_functional_arguments_are_refused():
    L = random_laplacian(21, N)
    m, d = mixed_profile()
    rates = levy_rates(1.0)
    with pytest.raises(ValueError, match="lines"):
        th.flow_cumulants(L, m, d, 1, 1.0, np.array([[0, 0]]), rates)
    with pytest.raises(ValueError, match="lines"):
        th.flow_cumulants(L, m, d, 1, 1.0, np.array([0, 1]), rates)
    with pytest.raises(ValueError, match="angle_reference"):
        th.stationary_cumulants(L, m, d, 1, 1.0, rates, angle_reference="median")
    with pytest.raises(ValueError, match="source_cumulants"):
        th.frequency_cumulants(L, m, d, 1, np.inf, rates)


def test_docstring_examples_run():
    for module in (_functionals, _exceedance):
        assert doctest.testmod(module, raise_on_error=True).failed == 0
