"""Modal decomposition of a network Laplacian, the zero mode excluded.

The linearised swing equations (paper ``eq:swinglin``) are diagonalised by the
eigenmodes ``L u_alpha = lambda_alpha u_alpha`` (paper ``eq:langevin2``). The zero mode
``u_1 = 1/sqrt(N)`` (a uniform rotation of all angles) is always excluded: every
quantity of this package refers to angles relative to the network mean.

With non-uniform damping (or a uniform ratio ``m_i/d_i``) the dynamics is diagonalised
instead by the modes of the *weighted* Laplacian ``W^{-1/2} L W^{-1/2}`` (``W = diag(d)``),
whose zero mode is ``W^{1/2} 1``; :func:`laplacian_modes` computes both kinds.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import scipy.linalg
import scipy.sparse as sp

__all__ = ["Modes", "laplacian_modes"]

logger = logging.getLogger(__name__)

_EPS = np.finfo(float).eps
#: Relative tolerance on ``|L - L^T|`` and on the row sums, in units of ``max |L_ii|``.
_LAPLACIAN_RTOL = 1e-9
#: LAPACK driver of :func:`scipy.linalg.eigh` (divide and conquer: the fastest on the grids
#: measured, and the most orthogonal eigenvectors).
EIGEN_DRIVER = "evd"


@dataclasses.dataclass(frozen=True, eq=False)
class Modes:
    """Eigenmodes of a (weighted) Laplacian with the zero mode removed.

    Attributes
    ----------
    eigenvalues : ndarray, shape (K,)
        ``lambda_alpha``, alpha = 2..N, ascending, in the units of ``L / weights``
        (pu for the plain Laplacian; 1/s for ``D^{-1/2} L D^{-1/2}`` with d in pu s).
    eigenvectors : ndarray, shape (N, K)
        Orthonormal columns ``u_alpha`` (of the weighted Laplacian).
    weights : ndarray, shape (N,)
        The node weights ``w_i`` of ``W^{-1/2} L W^{-1/2}`` (all ones for ``L`` itself).
    laplacian_diagonal : ndarray, shape (N,)
        ``L_ii`` of the unweighted Laplacian, pu (used for quadrature bounds).

    Notes
    -----
    ``K = N - 1``. A :class:`Modes` object is computed once per grid (and weights) by
    :func:`laplacian_modes` and can be passed to :func:`green_function` and
    :func:`stationary_cumulants` for any source, order, correlation time or noise.
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    weights: np.ndarray
    laplacian_diagonal: np.ndarray

    @property
    def n_nodes(self) -> int:
        """Number of nodes ``N``."""
        return self.eigenvectors.shape[0]

    @property
    def is_weighted(self) -> bool:
        """Whether these are modes of ``W^{-1/2} L W^{-1/2}`` with non-uniform ``W``."""
        return bool(np.ptp(self.weights) > 0)

    def check_nodes(self, n: int) -> None:
        """Raise ``ValueError`` unless these modes belong to an N = ``n`` network."""
        if n != self.n_nodes:
            raise ValueError(f"modes are for N = {self.n_nodes} nodes, got a problem with N = {n}")


def as_laplacian(L, what: str = "L") -> sp.csr_matrix | np.ndarray:
    """Validate a symmetric Laplacian (dense or sparse) and return it as float.

    Raises
    ------
    ValueError
        If ``L`` is not square, not finite, not symmetric or its rows do not sum to 0.
    """
    A = L.tocsr().astype(float) if sp.issparse(L) else np.asarray(L, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] < 2:
        raise ValueError(f"{what}: expected a square (N, N) Laplacian with N >= 2, got {A.shape}")
    diag = A.diagonal() if sp.issparse(A) else np.diag(A)
    scale = float(np.max(np.abs(diag))) if diag.size else 0.0
    if not np.isfinite(scale) or scale == 0.0:
        raise ValueError(f"{what}: the Laplacian must be finite with a non-zero diagonal")
    asym = abs(A - A.T).max() if sp.issparse(A) else np.max(np.abs(A - A.T))
    if asym > _LAPLACIAN_RTOL * scale:
        raise ValueError(f"{what}: not symmetric (max |L - L^T| = {asym:.3g})")
    rows = np.abs(np.asarray(A.sum(axis=1)).ravel())
    if rows.max() > _LAPLACIAN_RTOL * scale:
        bad = int(np.argmax(rows))
        raise ValueError(
            f"{what}: rows must sum to zero (row {bad} sums to {rows[bad]:.3g}, max |L_ii| = {scale:.3g})"
        )
    return A


def laplacian_modes(L, weights=None) -> Modes:
    """Eigenmodes of ``W^{-1/2} L W^{-1/2}``, the zero mode excluded (paper ``eq:langevin2``).

    Dense symmetric eigensolver, LAPACK's divide and conquer ``syevd``
    (:data:`EIGEN_DRIVER`): O(N^3) time, ``~3 * 8 N^2`` bytes. On GB (N = 2,155) it is
    faster than ``syevr`` (MRRR, the former driver) and ``numpy.linalg.eigh``, and its
    eigenvectors are orthonormal to ``|U^T U - I| ~ 4e-15`` where ``syevr``'s reach
    ``2e-12`` (``benchmarks/theory.py`` prints the three).

    Parameters
    ----------
    L : ndarray or scipy sparse matrix, shape (N, N)
        Symmetric Laplacian of a connected network (rows sum to 0), pu.
    weights : array_like, shape (N,), optional
        Positive node weights ``w_i`` (e.g. the damping ``d_i`` in pu s). Default: ones.

    Returns
    -------
    Modes
        ``N - 1`` eigenpairs, ascending.

    Raises
    ------
    ValueError
        If ``L`` is not a Laplacian, the network is disconnected (a second zero
        eigenvalue) or ``L`` is indefinite (a negative eigenvalue).
    """
    A = as_laplacian(L)
    n = A.shape[0]
    dense = A.toarray() if sp.issparse(A) else A.copy()
    diag = np.diag(dense).copy()
    if weights is None:
        w = np.ones(n)
    else:
        w = np.broadcast_to(np.asarray(weights, dtype=float), (n,)).copy()
        if not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError("weights must be finite and > 0")
        s = 1.0 / np.sqrt(w)
        dense *= s[:, None]
        dense *= s[None, :]
    lam, vec = scipy.linalg.eigh(dense, overwrite_a=True, check_finite=False, driver=EIGEN_DRIVER)
    _check_spectrum(lam, n)
    return Modes(
        eigenvalues=np.ascontiguousarray(lam[1:]),
        eigenvectors=np.ascontiguousarray(vec[:, 1:]),
        weights=w,
        laplacian_diagonal=diag,
    )


def _check_spectrum(lam: np.ndarray, n: int) -> None:
    """Raise if the spectrum has a negative or a second zero eigenvalue."""
    top = float(lam[-1])
    floor = 10.0 * n * _EPS * top
    if lam[0] < -floor:
        raise ValueError(
            f"the Laplacian is indefinite (eigenvalue {lam[0]:.3g}); "
            "negative-reactance branches need a Kron reduction first"
        )
    if lam[1] <= floor:
        n_zero = int(np.sum(lam <= floor))
        raise ValueError(
            f"the network is disconnected: {n_zero} zero eigenvalues (below {floor:.3g})"
        )
    logger.debug("modes: N = %d, lambda_2 = %.4g, lambda_N = %.4g", n, lam[1], top)
