"""Argument checks and conversions shared by the network modules (matrices, edges, indices)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

__all__: list[str] = []


#: Number of right-hand sides solved together in the blocked sparse solves.
SOLVE_BLOCK = 256

_EPS = np.finfo(float).eps
_SYMMETRY_RTOL = 1e-10
_ROW_SUM_RTOL = 1e-9
_PIVOT_RTOL = 1e3 * _EPS
_GROWTH_MAX = 1e8


def _factorize(M: sp.csc_matrix, what: str):
    """SuperLU factorisation; ValueError if (numerically) singular."""
    try:
        lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A")
    except RuntimeError as exc:
        raise ValueError(f"{what} is singular ({exc})") from exc
    pivots = np.abs(lu.U.diagonal())
    if pivots.size and pivots.min() <= M.shape[0] * _EPS * pivots.max():
        raise ValueError(
            f"{what} is numerically singular (pivot ratio {pivots.min() / pivots.max():.1e})"
        )
    return lu


def _as_square_csr(L) -> sp.csr_matrix:
    A = sp.csr_matrix(L, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expected a square matrix, got shape {A.shape}")
    A.sum_duplicates()
    A.eliminate_zeros()
    return A


def _is_symmetric(A: sp.csr_matrix) -> bool:
    if A.nnz == 0:
        return True
    return abs(A - A.T).max() <= _SYMMETRY_RTOL * np.abs(A.data).max()


def _as_symmetric_csr(L, what: str) -> sp.csr_matrix:
    A = _as_square_csr(L)
    if not _is_symmetric(A):
        raise ValueError(f"{what}: matrix is not symmetric")
    return A


def _has_zero_row_sums(A: sp.csr_matrix) -> bool:
    if A.nnz == 0:
        return True
    sums = np.abs(np.asarray(A.sum(axis=1)).ravel())
    return bool(sums.max() <= _ROW_SUM_RTOL * np.abs(A.diagonal()).max())


def _as_laplacian(L, what: str) -> sp.csr_matrix:
    A = _as_symmetric_csr(L, what)
    if not _has_zero_row_sums(A):
        raise ValueError(f"{what}: matrix is not a Laplacian (row sums are not zero)")
    return A


def _as_connected_laplacian(L, what: str) -> sp.csr_matrix:
    A = _as_laplacian(L, what)
    if A.shape[0] < 2:
        raise ValueError(f"{what}: need at least 2 buses")
    n_comp, _ = csgraph.connected_components(A, directed=False)
    if n_comp > 1:
        raise ValueError(f"{what}: the network has {n_comp} islands; metrics need a connected grid")
    return A


def _delete_rows_cols(A: sp.csr_matrix, drop: np.ndarray) -> sp.csr_matrix:
    keep = np.ones(A.shape[0], dtype=bool)
    keep[drop] = False
    idx = np.flatnonzero(keep)
    return A[idx][:, idx].tocsr()


def _as_edges(n: int, edges) -> np.ndarray:
    if int(n) != n or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    e = np.asarray(edges)
    if e.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if e.ndim != 2 or e.shape[1] != 2:
        raise ValueError(f"edges must have shape (E, 2), got {e.shape}")
    if not np.issubdtype(e.dtype, np.integer):
        if not np.all(np.mod(e, 1) == 0):
            raise ValueError("edges must hold integer bus indices")
    e = e.astype(np.int64)
    if e.min() < 0 or e.max() >= n:
        raise ValueError(f"edges reference bus indices outside 0..{n - 1}")
    return e


def _as_indices(n: int, idx, what: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(idx))
    if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
        raise ValueError(f"{what} must be a 1-d array of integer bus indices")
    arr = arr.astype(np.int64)
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        raise ValueError(f"{what} has bus indices outside 0..{n - 1}")
    return arr


def _index_mask(n: int, keep, what: str) -> np.ndarray:
    arr = np.asarray(keep)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise ValueError(f"{what}: bool mask must have length {n}, got shape {arr.shape}")
        return arr.copy()
    idx = _as_indices(n, arr, what)
    if np.any(np.diff(idx) <= 0):
        raise ValueError(f"{what}: indices must be sorted and unique")
    mask = np.zeros(n, dtype=bool)
    mask[idx] = True
    return mask
