"""p-particle Green's functions: heat-kernel quadrature against brute-force modal sums."""

from __future__ import annotations

import doctest
import itertools

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from theory_helpers import random_laplacian as _random_laplacian

import gridnoise.theory as th
from gridnoise.theory import _green, _quadrature


def random_laplacian(seed: int, n: int, density: float = 0.6, spread: float = 1.0) -> np.ndarray:
    """A stiffer default (``spread=1``) of :func:`theory_helpers.random_laplacian`."""
    return _random_laplacian(seed, n, density, spread)


def brute_force_green(L: np.ndarray, source: int, p: int) -> np.ndarray:
    """``sum_{alpha_1..alpha_p >= 2} prod_k u_{a_k,i0} u_{a_k,i} / sum_k lambda_{a_k}``, O(N^p)."""
    lam, U = np.linalg.eigh(L)
    lam, U = lam[1:], U[:, 1:]
    w = U * U[source]  # (N, K)
    out = np.zeros(L.shape[0])
    for idx in itertools.product(range(lam.size), repeat=p):
        out += np.prod(w[:, idx], axis=1) / lam[list(idx)].sum()
    return out


@pytest.mark.parametrize("p", [2, 3, 4])
@pytest.mark.parametrize(
    ("seed", "n", "spread"), [(0, 6, 0.5), (1, 8, 1.0), (2, 10, 0.3), (3, 7, 3.0)]
)
def test_green_function_matches_brute_force_sum(seed, n, spread, p):
    """G_p from the quadrature equals the O(N^p) modal sum to 1e-8 relative (stiff graph included)."""
    L = random_laplacian(seed, n, spread=spread)
    source = seed % n
    exact = brute_force_green(L, source, p)
    got = th.green_function(L, source, p)
    np.testing.assert_allclose(got, exact, rtol=1e-8, atol=1e-12 * np.abs(exact).max())


@pytest.mark.parametrize(("seed", "n", "spread"), [(1, 8, 1.0), (3, 7, 3.0)])
def test_sparse_route_matches_brute_force_sum(seed, n, spread):
    """exp(-sL) e_i0 by shifted sparse solves (no eigensolve) gives G_p to 1e-8 relative."""
    L = sp.csr_matrix(random_laplacian(seed, n, spread=spread))
    got = th.green_functions(L, [seed % n], (2, 3, 4), method="sparse")
    for p in (2, 3, 4):
        exact = brute_force_green(L.toarray(), seed % n, p)
        np.testing.assert_allclose(got[p][0], exact, rtol=1e-8, atol=1e-12 * np.abs(exact).max())


def test_contour_approximates_the_exponential_uniformly():
    """The rational (hyperbolic-contour) exp(-x) of the sparse route: error < 1e-12 on x >= 0."""
    z, c = _green._contour()
    x = np.concatenate([[0.0], np.logspace(-10, 12, 2000)])
    approx = (c[None, :] / (z[None, :] + x[:, None])).real.sum(axis=1)
    assert np.max(np.abs(approx - np.exp(-x))) < 1e-12


@pytest.mark.slow
def test_sparse_route_matches_dense_route_on_a_shipped_grid(operating_point):
    """pegase2869 (stiff, lambda_N/lambda_2 ~ 6e5): both routes agree to 1e-9 of G_p(i0,i0)."""
    L = operating_point("pegase2869").laplacian
    dense = th.green_functions(L, 8, (2, 3, 4), method="dense")
    sparse = th.green_functions(L, 8, (2, 3, 4), method="sparse")
    for p in (2, 3, 4):
        assert np.max(np.abs(sparse[p] - dense[p])) < 1e-9 * dense[p][8]


def test_green_function_one_is_the_pseudoinverse_dense_sparse_and_modes():
    """G_1 = L^+ (paper eq:grth, left side) by sparse solves, from modes, for several sources."""
    L = random_laplacian(4, 9)
    pinv = np.linalg.pinv(L)
    sources = np.array([0, 5, 8])
    np.testing.assert_allclose(
        th.green_function(sp.csr_matrix(L), sources, 1), pinv[sources], atol=1e-13
    )
    modes = th.laplacian_modes(L)
    np.testing.assert_allclose(th.green_function(L, 5, 1, modes=modes), pinv[5], atol=1e-13)


def test_several_sources_stack_single_source_rows():
    """A vector of sources returns the rows of the single-source calls (shared quadrature)."""
    L = random_laplacian(5, 8)
    modes = th.laplacian_modes(L)
    both = th.green_functions(modes, [2, 6], (2, 3, 4))
    for p in (2, 3, 4):
        assert both[p].shape == (2, 8)
        np.testing.assert_allclose(both[p][1], th.green_function(L, 6, p, modes=modes), rtol=1e-10)


@pytest.mark.parametrize("tol", [1e-3, 1e-5, 1e-7, 1e-9])
def test_quadrature_error_stays_within_documented_bound(tol):
    """|error| <= 3 tol max(G_p(i0,i0), G_p(i,i)) (green_function Notes), on a stiff graph.

    The rule must also be converging: the loosest tolerance is measurably inexact, so the
    bound is not met trivially by an over-resolved rule.
    """
    L = random_laplacian(6, 8, spread=2.5)
    modes = th.laplacian_modes(L)
    for p in (2, 3, 4):
        exact = brute_force_green(L, 1, p)
        diag = np.array([brute_force_green(L, i, p)[i] for i in range(8)])
        got = th.green_function(L, 1, p, modes=modes, tol=tol)
        bound = 3.0 * tol * np.maximum(diag[1], diag)
        assert np.all(np.abs(got - exact) <= bound)
    loose = th.green_function(L, 1, 2, modes=modes, tol=1e-3)
    assert np.max(np.abs(loose - brute_force_green(L, 1, 2))) > 1e-9 * np.abs(loose).max()


def test_trapezoid_step_meets_its_strip_bound():
    """The step h solves 2 / (cos a (exp(2 pi a/h) - 1)) = tol."""
    for tol in (1e-4, 1e-12):
        h = _quadrature.trapezoid_step(tol)
        a = _quadrature.STRIP_HALF_WIDTH
        assert 2.0 / (np.cos(a) * np.expm1(2 * np.pi * a / h)) == pytest.approx(tol, rel=1e-9)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 9), p=st.sampled_from([2, 3, 4]))
def test_green_function_is_symmetric_in_source_and_observer(seed, n, p):
    """G_p(i0, i) = G_p(i, i0), and G_p(i, i) > 0 (a sum of squares over the heat kernel)."""
    L = random_laplacian(seed, n, spread=1.5)
    G = th.green_functions(L, np.arange(n), (p,))[p]
    np.testing.assert_allclose(G, G.T, rtol=1e-9, atol=1e-14 * np.abs(G).max())
    assert np.all(np.diag(G) > 0)


def test_invalid_inputs_are_refused_with_reasons():
    """Disconnected, non-symmetric, bad order or source: ValueError naming the problem."""
    L = random_laplacian(7, 6)
    disconnected = np.zeros((4, 4))
    disconnected[:2, :2] = [[1, -1], [-1, 1]]
    disconnected[2:, 2:] = [[1, -1], [-1, 1]]
    with pytest.raises(ValueError, match="disconnected"):
        th.green_function(disconnected, 0, 2)
    asym = L.copy()
    asym[0, 1] -= 0.5
    asym[0, 0] += 0.5
    with pytest.raises(ValueError, match="symmetric"):
        th.green_function(asym, 0, 2)
    with pytest.raises(ValueError, match="orders"):
        th.green_function(L, 0, 5)
    with pytest.raises(ValueError, match="node indices"):
        th.green_function(L, 6, 2)
    with pytest.raises(ValueError, match="sum to zero"):
        th.green_function(L + np.eye(6), 0, 2)
    with pytest.raises(ValueError, match="method"):
        th.green_function(L, 0, 2, method="krylov")


def test_docstring_examples_run():
    """The numpydoc Examples of the Green's-function module execute as written."""
    assert doctest.testmod(_green, raise_on_error=False).failed == 0
