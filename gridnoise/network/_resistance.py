"""Resistance metrics of a connected Laplacian and the solver for ``L^+`` products.

Resistance distance, resistance centrality, Kirchhoff index, and the identity
``eq:grth`` between them and the pseudoinverse ``L^+`` (pu^-1); :class:`LaplacianSolver`
factorises the grounded Laplacian once and reuses it.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ._checks import SOLVE_BLOCK, _as_connected_laplacian, _as_indices, _factorize

__all__ = [
    "LaplacianSolver",
    "green_from_metrics",
    "kirchhoff_index",
    "laplacian_pseudoinverse",
    "pseudoinverse_diagonal",
    "resistance_centrality",
    "resistance_distance",
]


#: Largest N for which :func:`laplacian_pseudoinverse` builds the dense N x N ``L^+``.
PSEUDOINVERSE_MAX_NODES = 12000


def laplacian_pseudoinverse(L) -> np.ndarray:
    """Dense Moore-Penrose pseudo-inverse ``L^+ = (L + 11^T/N)^{-1} - 11^T/N``.

    Valid for a connected graph (``L`` non-singular on the subspace orthogonal to
    ``1``); ``L^+_{i0 i}`` is the single-particle Green's function, the left-hand
    side of paper ``eq:grth``. Cholesky (LAPACK ``potrf``/``potri``) when ``L`` is
    positive semi-definite, LU otherwise. Memory ``~ 2 * 8 N^2`` bytes.

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Laplacian, pu, N <= 12,000.

    Returns
    -------
    ndarray, shape (N, N)
        Symmetric, zero row sums, in pu^-1.
    """
    A = _as_connected_laplacian(L, "laplacian_pseudoinverse")
    n = A.shape[0]
    if n > PSEUDOINVERSE_MAX_NODES:
        raise ValueError(
            f"laplacian_pseudoinverse: N = {n} > {PSEUDOINVERSE_MAX_NODES}; use "
            "resistance_distance(L, sources) or pseudoinverse_diagonal(L) instead"
        )
    shifted = A.toarray() + 1.0 / n
    factor, info = scipy.linalg.lapack.dpotrf(shifted, lower=False)
    if info == 0:
        inv, info = scipy.linalg.lapack.dpotri(factor, lower=False, overwrite_c=True)
    if info == 0:
        inv = np.triu(inv)
        inv += np.triu(inv, 1).T
    else:
        inv = scipy.linalg.inv(shifted, overwrite_a=True, check_finite=False)
        inv = 0.5 * (inv + inv.T)
    inv -= 1.0 / n
    return inv


class LaplacianSolver:
    """A factorised Laplacian for repeated products with ``L^+``.

    One sparse LU of the grounded Laplacian serves :meth:`apply`, :attr:`diagonal`
    (computed on first use, then kept) and :meth:`resistance_rows`: build it once per
    grid and reuse it for every set of sources.

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Laplacian of a connected graph, pu.
    what : str
        Name used in the error for a Laplacian that is not one of a connected graph.
    """

    def __init__(self, L, what: str = "LaplacianSolver"):
        self._A = _as_connected_laplacian(L, what)
        self._lu = _grounded_lu(self._A)
        self._diagonal: np.ndarray | None = None

    @property
    def n_nodes(self) -> int:
        return self._A.shape[0]

    def apply(self, rhs) -> np.ndarray:
        """``L^+ @ rhs`` for a vector (N,) or a block of columns (N, K), pu^-1."""
        b = np.asarray(rhs, dtype=float)
        if b.ndim == 1:
            return _apply_pseudoinverse(self._lu, b[:, None])[:, 0]
        return _apply_pseudoinverse(self._lu, b)

    @property
    def diagonal(self) -> np.ndarray:
        """``L^+_ii`` (N,), pu^-1 (see :func:`pseudoinverse_diagonal`)."""
        if self._diagonal is None:
            self._diagonal = _pinv_diagonal(self._A, self._lu)
        return self._diagonal

    def resistance_rows(self, sources) -> np.ndarray:
        """Rows ``Omega[sources, :]`` of the resistance distance (S, N), pu^-1."""
        src = _as_indices(self.n_nodes, sources, "sources")
        return _resistance_rows(self._lu, src, self.diagonal)


def pseudoinverse_diagonal(L) -> np.ndarray:
    """Diagonal of ``L^+`` without forming it, by blocked sparse solves.

    With ``G`` the inverse of the grounded Laplacian (bus 0 grounded, padded with a
    zero row and column) and ``P = I - 11^T/N``, ``L^+ = P G P``, so
    ``L^+_ii = G_ii - 2 (G1)_i / N + 1^T G 1 / N^2``. Costs N - 1 sparse triangular
    solves (in blocks of 256) and ``O(256 N)`` memory.

    Returns
    -------
    ndarray, shape (N,)
        ``L^+_ii`` in pu^-1.
    """
    return LaplacianSolver(L, "pseudoinverse_diagonal").diagonal


def resistance_distance(L, sources=None) -> np.ndarray:
    """Resistance distance ``Omega_ij = L^+_ii + L^+_jj - 2 L^+_ij`` (ref. Kle93).

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Laplacian of a connected graph, pu (edge weights are conductances).
    sources : array_like of int, optional
        Rows to compute. If omitted, all pairs from the dense :func:`laplacian_pseudoinverse`.
        If given, by linear solves of the grounded Laplacian (columns ``L^+ e_s`` and
        :func:`pseudoinverse_diagonal`), without the dense ``L^+``.

    Returns
    -------
    ndarray, shape (N, N) or (S, N)
        ``Omega`` in pu^-1; zero on the diagonal / at the sources themselves.
    """
    if sources is None:
        pinv = laplacian_pseudoinverse(L)
        diag = np.diag(pinv).copy()
        omega = diag[:, None] + diag[None, :] - 2.0 * pinv
        np.fill_diagonal(omega, 0.0)
        return omega
    return LaplacianSolver(L, "resistance_distance").resistance_rows(sources)


def resistance_centrality(L) -> np.ndarray:
    """Resistance centrality ``C_1(i) = (N^-1 sum_j Omega_ij)^-1`` (paper, after ``eq:grth``).

    Uses ``N^-1 sum_j Omega_ij = L^+_ii + tr(L^+)/N``.

    Returns
    -------
    ndarray, shape (N,)
        ``C_1`` in pu.
    """
    diag = LaplacianSolver(L, "resistance_centrality").diagonal
    return 1.0 / (diag + diag.sum() / diag.size)


def kirchhoff_index(L) -> float:
    """Kirchhoff index ``Kf_1 = sum_{i<j} Omega_ij = N tr(L^+)`` (paper, after ``eq:grth``).

    Returns
    -------
    float
        In pu^-1. Unit-weight complete graph ``K_N``: ``N - 1``; ring ``C_N``: ``(N^3 - N)/12``.
    """
    diag = LaplacianSolver(L, "kirchhoff_index").diagonal
    return float(diag.size * diag.sum())


def green_from_metrics(L, source: int) -> np.ndarray:
    """Green's function of paper ``eq:grth`` from the resistance metrics.

    ``sum_alpha u_{alpha,i0} u_{alpha,i} / lambda_alpha
    = -1/2 [Omega_{i0 i} - C_1^-1(i0) - C_1^-1(i) + 2 Kf_1 / N^2]``,
    the sum running over the non-zero modes, i.e. ``L^+_{i0 i}``.

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Laplacian of a connected graph, pu.
    source : int
        The noise-source bus ``i0``.

    Returns
    -------
    ndarray, shape (N,)
        ``G(i0, i)`` for every bus ``i``, pu^-1.
    """
    solver = LaplacianSolver(L, "green_from_metrics")
    n = solver.n_nodes
    src = _as_indices(n, [source], "source")
    diag = solver.diagonal
    omega = solver.resistance_rows(src)
    inv_c1 = diag + diag.sum() / n
    kf = n * diag.sum()
    return -0.5 * (omega[0] - inv_c1[src[0]] - inv_c1 + 2.0 * kf / n**2)


def _resistance_rows(lu, src, diag) -> np.ndarray:
    """Rows ``Omega[src, :]`` by grounded solves, given ``diag(L^+)``."""
    n = diag.size
    rhs = np.zeros((n, src.size))
    rhs[src, np.arange(src.size)] = 1.0
    columns = _apply_pseudoinverse(lu, rhs)
    omega = diag[src][:, None] + diag[None, :] - 2.0 * columns.T
    omega[np.arange(src.size), src] = 0.0
    return omega


def _grounded_lu(A: sp.csr_matrix):
    """Sparse LU of ``L`` with bus 0's row and column deleted."""
    return _factorize(A[1:, 1:].tocsc(), "grounded Laplacian")


def _apply_pseudoinverse(lu, rhs: np.ndarray) -> np.ndarray:
    """``L^+ @ rhs`` via ``P G P`` (see :func:`pseudoinverse_diagonal`)."""
    b = rhs - rhs.mean(axis=0)
    x = np.zeros_like(b)
    x[1:] = lu.solve(np.asfortranarray(b[1:]))
    return x - x.mean(axis=0)


def _pseudoinverse_operator(A: sp.csr_matrix):
    lu = _grounded_lu(A)
    return lambda v: _apply_pseudoinverse(lu, np.asarray(v, dtype=float).reshape(-1, 1))[:, 0]


def _pinv_diagonal(A: sp.csr_matrix, lu) -> np.ndarray:
    n = A.shape[0]
    g_diag = np.zeros(n)
    for start in range(0, n - 1, SOLVE_BLOCK):
        idx = np.arange(start, min(start + SOLVE_BLOCK, n - 1))
        rhs = np.zeros((n - 1, idx.size), order="F")
        rhs[idx, np.arange(idx.size)] = 1.0
        g_diag[idx + 1] = lu.solve(rhs)[idx, np.arange(idx.size)]
    g_one = np.zeros(n)
    g_one[1:] = lu.solve(np.ones(n - 1))
    return g_diag - 2.0 * g_one / n + g_one.sum() / n**2
