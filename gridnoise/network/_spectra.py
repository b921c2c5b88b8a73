"""Spectra of Laplacians: reliable counts of negative eigenvalues, extreme eigenvalues."""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from ._checks import (
    _EPS,
    _GROWTH_MAX,
    _PIVOT_RTOL,
    _as_laplacian,
    _as_symmetric_csr,
    _delete_rows_cols,
    _has_zero_row_sums,
)
from ._resistance import _pseudoinverse_operator

__all__ = ["count_negative_eigenvalues", "extreme_eigenvalues"]

logger = logging.getLogger(__name__)


#: Largest N for which :func:`extreme_eigenvalues` uses a dense eigensolver.
DENSE_SPECTRUM_MAX_NODES = 1500

#: Largest N for the dense fallback of :func:`count_negative_eigenvalues`.
DENSE_INERTIA_MAX_NODES = 5000


def count_negative_eigenvalues(L) -> int:
    """Number of negative eigenvalues of a symmetric matrix, counted reliably.

    For a Laplacian (zero row sums) the change of variables ``y_i = x_i - x_g``
    gives ``T^T L T = diag(L_g, 0)``, where ``L_g`` is ``L`` with bus ``g``'s row and
    column deleted (grounded Laplacian), so by Sylvester's law of inertia ``L`` and
    ``L_g`` have the same number of negative eigenvalues; one bus is grounded in each
    connected component. The count is read from the signs of the pivots of a sparse
    symmetric ``L D L^T`` factorisation (SuperLU in symmetric mode, no row pivoting).
    If that factorisation pivoted off the diagonal, met a near-zero pivot or showed
    large growth, the count falls back to a dense eigensolver (N <= 5,000). A sparse
    shift-invert search near 0 is not used: it misses isolated negative eigenvalues.
    A symmetric matrix with non-zero row sums is factorised as is.

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Symmetric matrix, pu.

    Returns
    -------
    int
        Number of eigenvalues ``< 0`` (0 for a positive semi-definite Laplacian).

    Raises
    ------
    ValueError
        If ``L`` is not square and symmetric.
    RuntimeError
        If the sparse count is unreliable and N exceeds the dense fallback's limit.
    """
    A = _as_symmetric_csr(L, "count_negative_eigenvalues")
    if A.shape[0] == 0:
        return 0
    if _has_zero_row_sums(A):
        _, labels = csgraph.connected_components(A, directed=False)
        _, ground = np.unique(labels, return_index=True)
        A = _delete_rows_cols(A, ground)
        if A.shape[0] == 0:
            return 0
    count = _sparse_inertia(A)
    if count is not None:
        return count
    if A.shape[0] > DENSE_INERTIA_MAX_NODES:
        raise RuntimeError(
            f"count_negative_eigenvalues: the sparse LDL^T count is unreliable for this "
            f"matrix and N = {A.shape[0]} exceeds the dense fallback's limit "
            f"({DENSE_INERTIA_MAX_NODES})"
        )
    logger.info("sparse LDL^T inertia unreliable; dense eigvalsh fallback (N=%d)", A.shape[0])
    return _dense_inertia(A)


def _sparse_inertia(A: sp.csr_matrix) -> int | None:
    """Negative pivots of a symmetric sparse LDL^T, or None where it cannot be trusted."""
    scale = np.abs(A.data).max() if A.nnz else 0.0
    if scale == 0.0:
        return None
    csc = A.tocsc()
    for ordering in ("MMD_AT_PLUS_A", "COLAMD"):
        try:
            lu = spla.splu(
                csc,
                permc_spec=ordering,
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError:
            continue
        if not np.array_equal(lu.perm_r, lu.perm_c):
            continue
        pivots = lu.U.diagonal()
        if np.abs(pivots).min() <= _PIVOT_RTOL * scale:
            continue
        if np.abs(lu.U.data).max() > _GROWTH_MAX * scale:
            continue
        return int(np.count_nonzero(pivots < 0))
    return None


def _dense_inertia(A: sp.csr_matrix) -> int:
    w = scipy.linalg.eigvalsh(A.toarray())
    tol = A.shape[0] * _EPS * np.abs(w).max()
    if np.any(np.abs(w) <= tol):
        logger.warning(
            "matrix has %d eigenvalue(s) within %.1e of zero", (np.abs(w) <= tol).sum(), tol
        )
    return int(np.count_nonzero(w < -tol))


def extreme_eigenvalues(L) -> tuple[float, float]:
    """Algebraic connectivity ``lambda_2`` and largest eigenvalue ``lambda_N`` of ``L``.

    ``lambda_2`` is the smallest eigenvalue of ``L`` on the subspace orthogonal to the
    uniform mode ``1`` (0 for a disconnected graph, negative for an indefinite ``L``),
    ``lambda_N`` the largest. For N <= 1,500 both come from a dense eigensolver applied
    to ``L + c 11^T / N`` (``c`` above the spectrum moves the uniform mode out of the
    way). Otherwise ``lambda_N`` comes from Lanczos (``eigsh``, ``which='LA'``) and
    ``lambda_2`` from Lanczos on the pseudo-inverse ``L^+`` applied through a sparse
    factorisation of the grounded Laplacian, whose largest eigenvalue is
    ``1/lambda_2``: this converges independently of the stiffness ``lambda_N/lambda_2``
    (about 7e6 on GB). For an indefinite ``L`` the smallest eigenvalue is found
    directly (``which='SA'``).

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Laplacian, pu, N >= 2.

    Returns
    -------
    lambda_2, lambda_N : float
        In pu (the mode periods of ``eq:swinglin`` are ``2 pi sqrt(m / lambda)``).
    """
    A = _as_laplacian(L, "extreme_eigenvalues")
    n = A.shape[0]
    if n < 2:
        raise ValueError("extreme_eigenvalues: need at least 2 buses")
    if n <= DENSE_SPECTRUM_MAX_NODES:
        c = 2.0 * np.abs(A).sum(axis=1).max() + 1.0
        w = scipy.linalg.eigvalsh(A.toarray() + c / n)
        return float(w[0]), float(w[-2])
    lam_n = spla.eigsh(A, k=1, which="LA", return_eigenvectors=False)[0]
    return float(_algebraic_connectivity(A)), float(lam_n)


def _algebraic_connectivity(A: sp.csr_matrix) -> float:
    n_comp, _ = csgraph.connected_components(A, directed=False)
    if n_comp > 1:
        return 0.0
    if count_negative_eigenvalues(A) > 0:
        return spla.eigsh(A, k=1, which="SA", return_eigenvectors=False)[0]
    apply = _pseudoinverse_operator(A)
    op = spla.LinearOperator(A.shape, matvec=apply, dtype=float)
    return 1.0 / spla.eigsh(op, k=1, which="LA", return_eigenvectors=False)[0]
