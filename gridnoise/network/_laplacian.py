"""Weighted Laplacians from edge lists, and their Kron reduction onto a bus subset.

The linearised swing equations (paper ``eq:swinglin``) couple the buses through the
weighted Laplacian ``L`` defined under ``eq:swinglin``,
``L_ij = -B_ij cos(theta_i - theta_j)`` for ``i != j`` and ``L_ii = -sum_{j != i} L_ij``.
Kron reduction eliminates buses by a Schur complement (paper, Kron reduction and Schur
complement, refs. Kro39, Hor86). Weights are in pu (pu power per radian).
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from ._checks import (
    _ROW_SUM_RTOL,
    SOLVE_BLOCK,
    _as_edges,
    _as_square_csr,
    _factorize,
    _index_mask,
    _is_symmetric,
)

__all__ = ["edge_list", "kron_reduce", "laplacian"]

logger = logging.getLogger(__name__)


def laplacian(n: int, edges, weights) -> sp.csr_matrix:
    """Weighted graph Laplacian from an edge list.

    Parameters
    ----------
    n : int
        Number of buses ``N``.
    edges : array_like of int, shape (E, 2)
        Bus indices (0-based) of the edge ends; parallel edges are summed and
        self-loops (``i == j``) are dropped (they do not enter a Laplacian).
    weights : array_like of float, shape (E,)
        Edge weights ``B_ij cos(theta_i - theta_j)`` in pu; any sign.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (N, N)
        Symmetric ``L`` with ``L_ij = -w_ij`` off the diagonal and zero row sums
        (definition under paper ``eq:swinglin``). Exact zeros are not stored.

    Examples
    --------
    >>> laplacian(3, [[0, 1], [1, 2]], [1.0, 2.0]).toarray()
    array([[ 1., -1.,  0.],
           [-1.,  3., -2.],
           [ 0., -2.,  2.]])
    """
    e = _as_edges(n, edges)
    w = np.asarray(weights, dtype=float).reshape(-1)
    if w.shape[0] != e.shape[0]:
        raise ValueError(f"weights has {w.shape[0]} entries but edges has {e.shape[0]} rows")
    if not np.all(np.isfinite(w)):
        raise ValueError("weights must be finite")
    loop = e[:, 0] == e[:, 1]
    i, j, w = e[~loop, 0], e[~loop, 1], w[~loop]
    rows = np.concatenate([i, j, i, j])
    cols = np.concatenate([j, i, i, j])
    vals = np.concatenate([-w, -w, w, w])
    lap = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    lap.sum_duplicates()
    lap.eliminate_zeros()
    return lap


def edge_list(L) -> tuple[np.ndarray, np.ndarray]:
    """Edge list of a Laplacian, the inverse of :func:`laplacian`.

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Symmetric Laplacian, pu.

    Returns
    -------
    edges : ndarray of int64, shape (E, 2)
        One row ``(i, j)`` with ``i < j`` per non-zero off-diagonal entry, sorted.
    weights : ndarray of float, shape (E,)
        ``-L_ij``, pu.
    """
    upper = sp.triu(_as_square_csr(L), k=1).tocoo()
    upper.sum_duplicates()
    nonzero = upper.data != 0
    row, col, data = upper.row[nonzero], upper.col[nonzero], upper.data[nonzero]
    order = np.lexsort((col, row))
    edges = np.column_stack([row[order], col[order]]).astype(np.int64)
    return edges.reshape(-1, 2), -data[order]


def kron_reduce(L, keep) -> sp.csr_matrix:
    """Kron reduction (Schur complement) of ``L`` onto the buses ``keep``.

    ``L_red = L_kk - L_ke L_ee^{-1} L_ek`` with ``k`` the kept and ``e`` the
    eliminated buses (paper, Kron reduction and Schur complement, refs. Kro39, Hor86).
    ``L_ee`` is factorised once (SuperLU, minimum-degree ordering on ``A + A^T``) and
    solved against the columns of ``L_ek`` in blocks, so many eliminated buses are
    handled without a dense ``L_ee^{-1}``. Fill-in appears only between kept buses
    adjacent to a common connected group of eliminated buses, so the result stays
    sparse when the eliminated groups are small.

    Parameters
    ----------
    L : sparse or dense array, shape (N, N)
        Laplacian (or any square matrix with non-singular ``L_ee``), pu.
    keep : array_like
        Sorted int indices of the kept buses, or a bool mask of length N.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (K, K)
        The reduced matrix in the order of ``keep``; symmetrised (``(S + S^T)/2``)
        when ``L`` is symmetric; exact zeros dropped. For a Laplacian it is again a
        Laplacian; for non-negative weights its off-diagonal entries are <= 0.

    Raises
    ------
    ValueError
        If ``keep`` is invalid or empty, or ``L_ee`` is singular (e.g. a group of
        eliminated buses with no line to any kept bus).
    """
    A = _as_square_csr(L)
    n = A.shape[0]
    mask = _index_mask(n, keep, "keep")
    k, e = np.flatnonzero(mask), np.flatnonzero(~mask)
    if k.size == 0:
        raise ValueError("kron_reduce: keep is empty")
    if e.size == 0:
        return A.copy()
    rows_k, rows_e = A[k], A[e]
    L_kk, L_ke = rows_k[:, k], rows_k[:, e]
    L_ek, L_ee = rows_e[:, k], rows_e[:, e].tocsc()
    _check_eliminated_groups(A, e, L_ee, L_ek, L_ke)
    lu = _factorize(L_ee, "kron_reduce: L_ee")
    reduced = (L_kk - _schur_correction(lu, L_ke, L_ek)).tocsr()
    if _is_symmetric(A):
        reduced = ((reduced + reduced.T) * 0.5).tocsr()
    reduced.eliminate_zeros()
    reduced.sort_indices()
    logger.debug("Kron reduction %d -> %d buses, nnz %d", n, k.size, reduced.nnz)
    return reduced


def _schur_correction(lu, L_ke: sp.csr_matrix, L_ek: sp.csr_matrix) -> sp.csr_matrix:
    """``L_ke L_ee^{-1} L_ek`` as a sparse matrix, by blocked solves."""
    n_k = L_ke.shape[0]
    rows = np.flatnonzero(np.diff(L_ke.indptr))
    L_ek_csc = L_ek.tocsc()
    cols = np.flatnonzero(np.diff(L_ek_csc.indptr))
    left = L_ke[rows]
    r_all, c_all, v_all = [], [], []
    for start in range(0, cols.size, SOLVE_BLOCK):
        block = cols[start : start + SOLVE_BLOCK]
        x = lu.solve(np.asfortranarray(L_ek_csc[:, block].toarray()))
        y = np.asarray(left @ x)
        r, c = np.nonzero(y)
        r_all.append(rows[r])
        c_all.append(block[c])
        v_all.append(y[r, c])
    if not v_all:
        return sp.csr_matrix((n_k, n_k))
    data = (np.concatenate(v_all), (np.concatenate(r_all), np.concatenate(c_all)))
    return sp.csr_matrix(data, shape=(n_k, n_k))


def _check_eliminated_groups(A, e, L_ee, L_ek, L_ke) -> None:
    """Raise if a connected group of eliminated buses has no kept neighbour and zero row sums."""
    n_groups, labels = csgraph.connected_components(L_ee, directed=False)
    boundary = np.diff(L_ek.tocsr().indptr) > 0
    boundary |= np.diff(L_ke.tocsc().indptr) > 0
    touched = np.zeros(n_groups, dtype=bool)
    touched[labels[boundary]] = True
    isolated = ~touched[labels]
    if not isolated.any():
        return
    row_sums = np.abs(np.asarray(A[e[isolated]].sum(axis=1)).ravel())
    scale = max(np.abs(A.diagonal()).max(), 1e-300)
    if np.all(row_sums <= _ROW_SUM_RTOL * scale):
        raise ValueError(
            f"kron_reduce: {isolated.sum()} eliminated buses (indices {e[isolated][:10].tolist()}"
            f"{' ...' if isolated.sum() > 10 else ''}) are connected to no kept bus; "
            "L_ee is singular. Keep at least one bus of each island."
        )
