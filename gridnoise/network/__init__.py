"""Network Laplacians, Kron reduction, spectra and resistance metrics.

The linearised swing equations (paper ``eq:swinglin``) couple the buses through the
weighted Laplacian ``L`` defined under ``eq:swinglin``,
``L_ij = -B_ij cos(theta_i - theta_j)`` for ``i != j`` and ``L_ii = -sum_{j != i} L_ij``.
This module builds such matrices from edge lists, reduces them onto a bus subset
(Kron reduction, a Schur complement), counts their negative eigenvalues reliably,
summarises their spectrum and computes the graph metrics in which the paper's
results are phrased (hop distances, resistance distance, resistance centrality,
Kirchhoff index, and the identity ``eq:grth`` between them and ``L^+``).

Weights and matrix entries are in per unit of the case's power base (pu, i.e. pu
power per radian of angle difference); every function is a pure function of its
array arguments. Bus indices are positions ``0 .. N-1`` in the case's bus order.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

__all__ = [
    "LaplacianSolver",
    "connected_components",
    "count_negative_eigenvalues",
    "edge_list",
    "extreme_eigenvalues",
    "green_from_metrics",
    "hop_distances",
    "is_connected",
    "kirchhoff_index",
    "kron_reduce",
    "laplacian",
    "laplacian_pseudoinverse",
    "nearest_source_distance",
    "pseudoinverse_diagonal",
    "resistance_centrality",
    "resistance_distance",
]

logger = logging.getLogger(__name__)

#: Largest N for which :func:`extreme_eigenvalues` uses a dense eigensolver.
DENSE_SPECTRUM_MAX_NODES = 1500
#: Largest N for the dense fallback of :func:`count_negative_eigenvalues`.
DENSE_INERTIA_MAX_NODES = 5000
#: Largest N for which :func:`laplacian_pseudoinverse` builds the dense N x N ``L^+``.
PSEUDOINVERSE_MAX_NODES = 12000
#: Number of right-hand sides solved together in the blocked sparse solves.
SOLVE_BLOCK = 256

_EPS = np.finfo(float).eps
_SYMMETRY_RTOL = 1e-10
_ROW_SUM_RTOL = 1e-9
_PIVOT_RTOL = 1e3 * _EPS
_GROWTH_MAX = 1e8


# --------------------------------------------------------------------------- building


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


# ----------------------------------------------------------------------- Kron reduction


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


# ---------------------------------------------------------------------- connectivity


def connected_components(n: int, edges) -> tuple[int, np.ndarray]:
    """Connected components of the graph with ``n`` buses and the given edges.

    Returns
    -------
    n_components : int
    labels : ndarray of int, shape (N,)
        Component label of each bus, ``0 .. n_components - 1``.
    """
    return csgraph.connected_components(_adjacency(n, edges), directed=False)


def is_connected(n: int, edges) -> bool:
    """Whether the graph with ``n >= 1`` buses and the given edges is connected."""
    return connected_components(n, edges)[0] == 1


# --------------------------------------------------------------------------- inertia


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


# -------------------------------------------------------------------------- spectrum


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


# ------------------------------------------------------------------------- distances


def hop_distances(n: int, edges, sources) -> np.ndarray:
    """Geodesic (hop) distances from each source to every bus.

    Parameters
    ----------
    n : int
        Number of buses.
    edges : array_like of int, shape (E, 2)
        Edge list (direction and multiplicity ignored).
    sources : array_like of int, shape (S,)
        Source bus indices.

    Returns
    -------
    ndarray of int64, shape (S, N)
        Number of lines on a shortest path (breadth-first search); -1 where a bus
        is unreachable.
    """
    src = _as_indices(n, sources, "sources")
    dist = csgraph.shortest_path(
        _adjacency(n, edges), method="D", directed=False, unweighted=True, indices=src
    )
    return _int_distances(dist.reshape(src.size, n))


def nearest_source_distance(n: int, edges, sources) -> np.ndarray:
    """Hops from every bus to its nearest source (multi-source breadth-first search).

    Returns
    -------
    ndarray of int64, shape (N,)
        0 on sources, -1 where no source is reachable.
    """
    src = _as_indices(n, sources, "sources")
    e = _as_edges(n, edges)
    hub = np.column_stack([np.full(src.size, n), src])
    dist = csgraph.shortest_path(
        _adjacency(n + 1, np.vstack([e, hub])),
        method="D",
        directed=False,
        unweighted=True,
        indices=[n],
    )[0, :n]
    return _int_distances(dist - 1.0)


# ---------------------------------------------------------------- resistance metrics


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


# --------------------------------------------------------------------------- helpers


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


def _adjacency(n: int, edges) -> sp.csr_matrix:
    e = _as_edges(n, edges)
    ones = np.ones(e.shape[0])
    return sp.csr_matrix((ones, (e[:, 0], e[:, 1])), shape=(n, n))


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


def _int_distances(dist: np.ndarray) -> np.ndarray:
    out = np.full(dist.shape, -1, dtype=np.int64)
    finite = np.isfinite(dist)
    out[finite] = np.rint(dist[finite]).astype(np.int64)
    return out
