"""The paper's closed forms, each tested where it holds, and its discrepancies measured.

p = 2 forms hold for any OU noise and must equal the exact engine. The p >= 3 short-tau0
forms assume the paper's correlators eq:3pcorr/eq:4pcorr (a product over all pairs of
times); they are tested against a brute-force evaluation of that kernel, and their ratio
to the exact Lévy-driven OU result is checked to be the documented one (docs/theory.md).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.integrate
from theory_helpers import A3, A4, SIGMA, levy_rates, random_laplacian

import gridnoise.network as network
import gridnoise.theory as th


def paper_kernel_cumulant(
    L: np.ndarray, source: int, p: int, a_p: float, tau0: float
) -> np.ndarray:
    """kappa_p of the Kuramoto model (m = 0, d = 1) under the paper's kernel, O(N^p p!).

    ``<dP(t1)..dP(tp)>_c = a_p sigma^p prod_{k<l} exp(-|t_k - t_l|/tau0)``: ordering the
    times back from the observation, ``u_(1) <= .. <= u_(p)``, with gaps ``g_j``, the
    mode product integrates to ``prod_j 1 / (sum_{k>=j} lambda_(k) + (j-1)(p-j+1)/tau0)``.
    """
    lam, U = np.linalg.eigh(L)
    lam, U = lam[1:], U[:, 1:]
    w = U * U[source]
    gaps = np.array([(j - 1) * (p - j + 1) / tau0 for j in range(1, p + 1)])
    out = np.zeros(L.shape[0])
    for idx in itertools.product(range(lam.size), repeat=p):
        kernel = 0.0
        for perm in itertools.permutations(idx):
            tails = np.cumsum(lam[list(perm)][::-1])[::-1]
            kernel += 1.0 / np.prod(tails + gaps)
        out += np.prod(w[:, idx], axis=1) * kernel
    return a_p * SIGMA**p * out


def test_eq_grth_holds_with_the_network_metrics():
    """G_1 = -1/2 [Omega - C1^-1(i0) - C1^-1(i) + 2 Kf1/n^2] (eq:grth) to 1e-10."""
    L = random_laplacian(30, 12, spread=1.0)
    omega = network.resistance_distance(L)
    c1 = network.resistance_centrality(L)
    kf = network.kirchhoff_index(L)
    for source in (0, 7):
        got = th.eq_grth(omega[source], c1, kf, source)
        np.testing.assert_allclose(
            got, th.green_function(L, source, 1), atol=1e-10 * np.abs(got).max()
        )


@pytest.mark.parametrize("d", [1.0, 0.4])
@pytest.mark.parametrize("tau0", [0.05, 0.7, 20.0])
def test_eq_variance_equals_exact_variance(tau0, d):
    """Supplement eq:variance (m = 0) is the exact OU variance at any tau0."""
    L = random_laplacian(31, 7)
    exact = th.stationary_cumulants(L, 0.0, d, 2, tau0, levy_rates(tau0), orders=(2,), tol=1e-12)[2]
    np.testing.assert_allclose(th.eq_variance(L, 2, SIGMA, tau0, d), exact, rtol=1e-9)


@pytest.mark.parametrize(("m", "d"), [(0.5, 0.4), (2.0, 0.3), (0.05, 1.0)])
@pytest.mark.parametrize("tau0", [0.05, 0.7, 20.0])
def test_eq_moments_sm_equals_exact_variance(m, d, tau0):
    """Supplement eq_moments_SM (homogeneous inertia) is the exact OU variance at any tau0.

    Covers under-, critically- and over-damped modes; at m = 0 it reduces to eq:variance.
    """
    L = random_laplacian(32, 7)
    modes = th.laplacian_modes(L)
    exact = th.stationary_cumulants(
        L, m, d, 5, tau0, levy_rates(tau0), orders=(2,), modes=modes, tol=1e-12
    )[2]
    np.testing.assert_allclose(th.eq_moments_SM(modes, 5, SIGMA, tau0, m, d), exact, rtol=1e-9)
    np.testing.assert_allclose(
        th.eq_moments_SM(modes, 5, SIGMA, tau0, 0.0, d),
        th.eq_variance(modes, 5, SIGMA, tau0, d),
        rtol=1e-12,
    )


def test_eq_varshort_is_the_white_noise_limit_with_inertia():
    """eq:varshort: exact kappa_2 / eq:varshort -> 1 as tau0 -> 0 (at least linearly)."""
    L = random_laplacian(33, 7)
    modes = th.laplacian_modes(L)
    m, d = 0.6, 0.5
    err = []
    for tau0 in (1e-3, 1e-4):
        k = th.stationary_cumulants(L, m, d, 1, tau0, levy_rates(tau0), orders=(2,), modes=modes)[2]
        err.append(np.max(np.abs(k / th.eq_varshort(modes, 1, SIGMA, tau0, m, d) - 1)))
    assert err[1] < 1e-5 and err[0] / err[1] > 9.0  # O(tau0^2) with inertia: h ~ t^2 at t -> 0


def test_eq_skew_is_exact_under_the_paper_kernel():
    """Supplement eq:skew equals the brute-force paper-kernel kappa_3 at finite tau0, and
    tends to a3 sigma^3 G1^3 (tau0 -> inf) and eq:skew_coupled (tau0 -> 0)."""
    L = random_laplacian(34, 5)
    for tau0 in (0.1, 1.0, 10.0):
        np.testing.assert_allclose(
            th.eq_skew(L, 0, SIGMA, A3, tau0), paper_kernel_cumulant(L, 0, 3, A3, tau0), rtol=1e-12
        )
    long = th.eq_skew(L, 0, SIGMA, A3, 1e7)
    np.testing.assert_allclose(long, th.eq_moments(L, 0, SIGMA, A3, 3), rtol=1e-5)
    tau0 = 1e-6
    short = th.eq_skew(L, 0, SIGMA, A3, tau0)
    np.testing.assert_allclose(
        short, th.eq_skew_coupled(L, 0, SIGMA, A3, tau0), rtol=1e-4, atol=1e-4 * np.abs(short).max()
    )


def test_eq_kurtosis_coupled_is_the_paper_kernel_white_noise_limit():
    """eq:kurtosis_coupled ((2/3) a4 sigma^4 tau0^3 G4) is the tau0 -> 0 limit of the paper kernel."""
    L = random_laplacian(35, 4)
    tau0 = 1e-6
    np.testing.assert_allclose(
        paper_kernel_cumulant(L, 1, 4, A4, tau0),
        th.eq_kurtosis_coupled(L, 1, SIGMA, A4, tau0),
        rtol=1e-4,
    )


def test_short_tau_prefactors_differ_from_levy_ou_by_the_documented_ratios():
    """Exact Lévy-OU / published at tau0 -> 0, m = 0, d = 1: eq:skew_coupled x2,
    eq:kurts x(3 a3), eq:kurtosis_coupled x6 (prefactors 3/2, 1 without a3, 2/3 vs 3, 3, 4)."""
    L = random_laplacian(36, 7)
    modes = th.laplacian_modes(L)
    tau0 = 1e-6
    k = th.stationary_cumulants(L, 0.0, 1.0, 3, tau0, levy_rates(tau0), modes=modes, tol=1e-10)
    np.testing.assert_allclose(
        k[3],
        2.0 * th.eq_skew_coupled(modes, 3, SIGMA, A3, tau0),
        rtol=1e-4,
        atol=1e-4 * np.abs(k[3]).max(),
    )
    np.testing.assert_allclose(
        k[3],
        3.0 * A3 * th.eq_kurts(modes, 3, SIGMA, tau0, 1.0),
        rtol=1e-4,
        atol=1e-4 * np.abs(k[3]).max(),
    )
    np.testing.assert_allclose(
        k[4], 6.0 * th.eq_kurtosis_coupled(modes, 3, SIGMA, A4, tau0), rtol=1e-4
    )


def test_eq_skewness_has_the_right_kernel_and_prefactor_one():
    """eq:skewness (inertia, tau0 -> 0): exact Lévy-OU kappa_3 -> 3 x eq:skewness."""
    L = random_laplacian(37, 6)
    modes = th.laplacian_modes(L)
    m, d = 0.5, 0.4
    err = []
    for tau0 in (1e-3, 1e-4):
        k = th.stationary_cumulants(L, m, d, 0, tau0, levy_rates(tau0), orders=(3,), modes=modes)[3]
        pub = th.eq_skewness(modes, 0, SIGMA, A3, tau0, m, d)
        err.append(np.max(np.abs(k - 3.0 * pub)) / np.max(np.abs(k)))
    assert err[1] < 1e-4 and err[0] / err[1] > 9.0


def test_paper_kernel_prefactor_is_the_pair_product_integral():
    """C_3 = int int exp(-(|x| + |y| + |x - y|)) dx dy = 3/2, C_2 = 2, C_4 = 2/3."""

    def kernel(y, x):
        return math.exp(-(abs(x) + abs(y) + abs(x - y)))

    # x > 0 half (symmetric), split at the kinks y = 0 and y = x
    pieces = [(-40.0, lambda x: 0.0), (lambda x: 0.0, lambda x: x), (lambda x: x, 40.0)]
    c3 = 2.0 * sum(
        scipy.integrate.dblquad(kernel, 0.0, 40.0, lo, hi, epsabs=1e-12)[0] for lo, hi in pieces
    )
    assert c3 == pytest.approx(th.paper_kernel_prefactor(3), rel=1e-7)
    assert th.paper_kernel_prefactor(2) == 2.0
    assert th.paper_kernel_prefactor(4) == pytest.approx(2.0 / 3.0)


def test_multisource_moments_match_exact_engine_and_gaussianize():
    """Correct eq_momentsM: kappa_2, kappa_4 are the exact tau0 = inf sums over sources, and
    <theta^4>/kappa_2^2 -> 3 as M grows, while the printed form tends to 3/2.

    On the complete graph every G_1(s, i), s != i, equals -1/n^2, so the ratios are
    3 + a4/M (correct) and (M + 3 M (M-1)/2) / M^2 (printed).
    """
    n, M = 12, 10
    L = n * np.eye(n) - np.ones((n, n))
    sources = np.arange(M)
    k2, k4, m4 = th.multisource_moments(L, sources, SIGMA, A4)
    exact = th.stationary_cumulants(
        L,
        0.3,
        0.5,
        sources,
        np.inf,
        orders=(2, 4),
        source_cumulants={2: SIGMA**2, 4: A4 * SIGMA**4},
    )
    np.testing.assert_allclose(k2, exact[2], rtol=1e-12)
    np.testing.assert_allclose(k4, exact[4], rtol=1e-12)
    observer = n - 1
    assert m4[observer] / k2[observer] ** 2 == pytest.approx(3.0 + A4 / M, rel=1e-12)
    printed = th.eq_momentsM(L, sources, SIGMA)[observer] / k2[observer] ** 2
    assert printed == pytest.approx((M + 1.5 * M * (M - 1)) / M**2, rel=1e-12)


@pytest.mark.slow
def test_eq_grth_on_a_shipped_grid(operating_point):
    """eq:grth to 1e-10 on case118 at its operating point (sparse metrics vs modes)."""
    L = operating_point("case118").laplacian
    omega = network.resistance_distance(L, [5])[0]
    got = th.eq_grth(omega, network.resistance_centrality(L), network.kirchhoff_index(L), 5)
    np.testing.assert_allclose(got, th.green_function(L, 5, 1), atol=1e-10 * np.abs(got).max())
