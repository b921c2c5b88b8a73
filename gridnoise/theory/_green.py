"""Multi-particle Green's functions of the Laplacian, by a heat-kernel quadrature.

The p-particle Green's function (paper ``eq:varshort``, ``eq:kurts``,
``eq:kurtosis_coupled``; Supplement ``G_2`` after ``eq:variance``)

``G_p(i0, i) = sum_{alpha_1..alpha_p >= 2} prod_k u_{alpha_k,i0} u_{alpha_k,i}
/ (lambda_{alpha_1} + ... + lambda_{alpha_p})``

has O(N^p) terms. Since ``1/Lambda = int_0^inf exp(-s Lambda) ds``,

``G_p(i0, i) = int_0^inf K_{i0 i}(s)^p ds``,  ``K(s) = exp(-s L) - 11^T/N``,

and ``K_{i0 i}(s) = sum_{alpha >= 2} u_{alpha,i0} u_{alpha,i} exp(-lambda_alpha s)`` costs
O(N) per entry: one row of ``K`` at ``n_q`` times is an ``(n_q x N) @ (N x N)`` product.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._modes import Modes, as_laplacian, laplacian_modes
from ._quadrature import log_trapezoid, trapezoid_step

__all__ = [
    "DEFAULT_TOL",
    "DENSE_MAX_NODES",
    "green_function",
    "green_functions",
    "heat_kernel_rule",
]

logger = logging.getLogger(__name__)

#: Default relative accuracy of :func:`green_function` (see its Notes).
DEFAULT_TOL = 1e-12
#: Memory budget of one block of heat-kernel rows, bytes.
_BLOCK_BYTES = 64 * 2**20
#: ``method="auto"`` uses the dense eigensolver up to this N, the sparse route above
#: (on two cores, N = 9,216: eigensolve 80-250 s vs. 37-43 s for the sparse G2..G4).
DENSE_MAX_NODES = 4000
#: Hyperbolic Bromwich contour for ``exp(-x) = (1/2 pi i) int e^z / (z + x) dz``
#: (Weideman & Trefethen, Math. Comp. 76, 1341 (2007)): ``z = mu (1 + sin(i theta - alpha))``
#: at ``theta = k h``, ``|k| <= _CONTOUR_HALF``; uniform error ~1e-13 on ``x >= 0`` (measured).
_CONTOUR_HALF = 14
_CONTOUR_ALPHA = 1.1721


def green_function(
    L, source, order: int, *, modes: Modes | None = None, tol: float = DEFAULT_TOL, method="auto"
):
    """p-particle Green's function ``G_p(source, i)`` of a network Laplacian.

    ``G_p(i0, i) = sum_{alpha_1..alpha_p >= 2} prod_k u_{alpha_k,i0} u_{alpha_k,i} /
    (lambda_{alpha_1} + ... + lambda_{alpha_p})``: ``G_1`` is ``L^+`` (paper ``eq:varlong``,
    ``eq:grth``), ``G_2`` the short-``tau0`` variance kernel (``eq:varshort`` at m = 0),
    ``G_3`` and ``G_4`` those of the skewness (``eq:kurts``) and kurtosis
    (``eq:kurtosis_coupled``).

    Parameters
    ----------
    L : ndarray, scipy sparse matrix (N, N) or Modes
        Symmetric Laplacian of a connected network, pu (or its :func:`laplacian_modes`).
    source : int or array_like of int
        Source node index ``i0`` (0-based), or several.
    order : int
        ``p`` in {1, 2, 3, 4}.
    modes : Modes, optional
        Precomputed :func:`laplacian_modes` of ``L`` (unweighted); computed if omitted
        (for ``order = 1`` without modes a sparse linear solve is used instead).
    tol : float
        Relative accuracy of the quadrature (``order >= 2``), see Notes.
    method : {"auto", "dense", "sparse"}
        ``dense``: heat-kernel rows from the modes (eigensolve O(N^3) once, then
        O(n_q N^2)). ``sparse``: rows ``exp(-s L) e_i0`` from a rational (contour)
        approximation, 15 shifted sparse LU solves per quadrature node, no eigensolve
        and O(nnz) memory. ``auto``: dense if ``modes`` is given or N <= 4,000.

    Returns
    -------
    ndarray, shape (N,) for one source, (n_sources, N) for several
        ``G_p`` in pu^-1 (a sum of ``1/lambda`` terms for every p).

    Notes
    -----
    ``G_p = int K^p ds`` is integrated by the trapezoidal rule in ``ln s`` on
    ``[s_min, s_max]`` (:func:`heat_kernel_rule`). With
    ``|K_{i0 i}(s e^{iy})| <= (K_{i0 i0} + K_{ii})(s cos y) / 2`` the integrand's norm on
    the strip ``|Im ln s| < a`` is at most ``(G_p(i0,i0) + G_p(i,i)) / (2 cos a)``, so the
    discretisation error is at most ``tol * (G_p(i0,i0) + G_p(i,i)) / 2``. The truncations
    add at most ``tol * min_i G_p(i,i)`` each (``|K| <= 1`` below ``s_min``;
    ``|K| <= exp(-lambda_2 s)`` above ``s_max``; ``G_p(i,i) >= (1-1/N)^{p+1} / (p L_ii)``
    by Jensen's inequality; the discrete tails exceed the integral ones by at most
    ``h / (1 - e^{-h}) < 1.2``). Altogether

    ``|error| <= 3 tol max(G_p(i0,i0), G_p(i,i))``,

    a bound relative to the diagonal (the source's own) Green's function; far from the
    source ``G_p`` itself may be much smaller. Cost: ``n_q = ln(s_max/s_min) / h`` rows,
    about 150-180 for ``tol = 1e-12`` on the stiff shipped grids, each an O(N^2) product
    (dense) or 15 sparse LU solves (sparse), plus the eigensolve when dense without ``modes``.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])  # one line: lambda_2 = 2, u_2 = (1, -1)/sqrt 2
    >>> green_function(L, 0, 2)  # (1/2)^2 / (2 + 2) per entry, sign (+, -)^2
    array([0.0625, 0.0625])
    """
    return green_functions(L, source, (order,), modes=modes, tol=tol, method=method)[order]


def green_functions(
    L, sources, orders=(2, 3, 4), *, modes: Modes | None = None, tol=DEFAULT_TOL, method="auto"
):
    """Several orders of :func:`green_function` from one shared set of heat-kernel rows.

    Parameters
    ----------
    L, sources, modes, tol, method
        As in :func:`green_function`.
    orders : iterable of int
        Orders ``p`` in {1, 2, 3, 4}.

    Returns
    -------
    dict
        ``{p: ndarray}`` of shape (N,) for a scalar source, (n_sources, N) otherwise.
    """
    orders = tuple(sorted({int(p) for p in orders}))
    if not orders or any(p not in (1, 2, 3, 4) for p in orders):
        raise ValueError(f"orders must be in {{1, 2, 3, 4}}, got {orders}")
    if isinstance(L, Modes):
        modes = L if modes is None else modes
    A = as_laplacian(L) if modes is None else None
    n = A.shape[0] if A is not None else modes.n_nodes
    scalar = np.ndim(sources) == 0
    src = np.atleast_1d(np.asarray(sources))
    if src.dtype.kind not in "iu" or src.ndim != 1 or np.any((src < 0) | (src >= n)):
        raise ValueError(f"sources must be node indices in 0..{n - 1}, got {sources!r}")
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    sparse = method == "sparse" or (method == "auto" and modes is None and n > DENSE_MAX_NODES)
    out: dict[int, np.ndarray] = {}
    if (orders == (1,) and modes is None) or sparse:
        if A is None:
            raise ValueError("method='sparse' needs the Laplacian itself, not modes")
        if 1 in orders:
            out[1] = _pseudoinverse_rows(A, src)
        high = tuple(p for p in orders if p >= 2)
        if high:
            out.update(_sparse_heat_kernel_powers(A, src, high, tol))
    else:
        if modes is None:
            modes = laplacian_modes(A)
        modes.check_nodes(n)
        if modes.is_weighted:
            raise ValueError("green_function needs the modes of L itself (unweighted)")
        if 1 in orders:
            out[1] = (modes.eigenvectors[src] / modes.eigenvalues) @ modes.eigenvectors.T
        high = tuple(p for p in orders if p >= 2)
        if high:
            out.update(_heat_kernel_powers(modes, src, high, tol))
    return {p: (g[0] if scalar else g) for p, g in out.items()}


def heat_kernel_rule(modes: Modes, orders, tol: float):
    """Nodes and weights in ``s`` for ``int_0^inf K(s)^p ds``, p in ``orders``.

    Returns
    -------
    nodes, weights, coarse : ndarray
        See :func:`gridnoise.theory._quadrature.log_trapezoid`; ``s`` in pu^-1.
    """
    return _rule(
        modes.n_nodes,
        float(modes.eigenvalues[0]),
        float(np.max(modes.laplacian_diagonal)),
        orders,
        tol,
    )


def _rule(n: int, lam2: float, lmax: float, orders, tol: float):
    """:func:`heat_kernel_rule` from ``N``, ``lambda_2`` and ``max_i L_ii``."""
    p_lo, p_hi = min(orders), max(orders)
    floor = (1.0 - 1.0 / n) ** (p_hi + 1)  # Jensen: G_p(i,i) >= floor / (p L_ii)
    s_min = tol * floor / (p_hi * lmax)
    s_max = math.log(lmax / (tol * lam2 * floor)) / (p_lo * lam2)
    return log_trapezoid(s_min, s_max, trapezoid_step(tol))


def _heat_kernel_powers(modes: Modes, src: np.ndarray, orders, tol: float) -> dict:
    """``{p: sum_k w_k K(s_k)[src, :]^p}`` in blocks of heat-kernel rows."""
    nodes, weights, coarse = heat_kernel_rule(modes, orders, tol)
    lam, U = modes.eigenvalues, modes.eigenvectors
    n = U.shape[0]
    decay = np.exp(-np.outer(nodes, lam))  # (n_q, K)
    acc = {p: np.zeros((src.size, n)) for p in orders}
    est = {p: np.zeros((src.size, n)) for p in orders}
    per_source = max(1, _BLOCK_BYTES // (8 * n * nodes.size))
    for start in range(0, src.size, per_source):
        block = src[start : start + per_source]
        left = (decay[None, :, :] * U[block][:, None, :]).reshape(-1, lam.size)
        kernel = (left @ U.T).reshape(block.size, nodes.size, n)  # K(s_k)[i0, i]
        power = np.ones_like(kernel)
        for p in range(1, max(orders) + 1):
            power *= kernel
            if p in acc:
                acc[p][start : start + block.size] = weights @ power
                est[p][start : start + block.size] = coarse @ power
    for p in orders:
        diag = np.abs(acc[p][np.arange(src.size), src])
        err = np.max(np.abs(acc[p] - est[p]), axis=1) / diag
        logger.debug(
            "G_%d: %d nodes, step-2h estimate %.2e (relative to G_p(i0,i0))",
            p,
            nodes.size,
            float(err.max()),
        )
    return acc


def _contour():
    """Nodes ``z_k`` and weights ``c_k`` (k >= 0) with ``exp(-x) ~ sum_k Re(c_k / (z_k + x))``."""
    half = _CONTOUR_HALF
    h = 1.0818 / half
    mu = 4.4921 * half
    theta = h * np.arange(half + 1)
    z = mu * (1.0 + np.sin(1j * theta - _CONTOUR_ALPHA))
    c = h / np.pi * np.exp(z) * mu * np.cos(1j * theta - _CONTOUR_ALPHA)  # 2 x (h/2pi i) dz e^z
    c[0] *= 0.5  # theta = 0 is its own mirror image
    return z, c


def _sparse_heat_kernel_powers(A, src: np.ndarray, orders, tol: float) -> dict:
    """As :func:`_heat_kernel_powers`, with ``exp(-s L) e_i0`` from shifted sparse solves.

    ``exp(-s L) b = (1/2 pi i) int e^z (z + s L)^{-1} b dz`` on a hyperbola enclosing the
    spectrum of ``-s L``; by conjugate symmetry only the 15 nodes with ``theta >= 0`` are
    solved (SuperLU, COLAMD ordering). The uniform error on ``exp(-x), x >= 0`` is about
    1e-13, i.e. an absolute error of 1e-13 on each heat-kernel entry.
    """
    from gridnoise.network import extreme_eigenvalues

    n = A.shape[0]
    csc = sp.csc_matrix(A, dtype=complex)
    eye = sp.identity(n, dtype=complex, format="csc")
    lam2, _ = extreme_eigenvalues(A)
    if not lam2 > 0:
        raise ValueError(f"the network is disconnected or indefinite (lambda_2 = {lam2:.3g})")
    lmax = float(np.max(A.diagonal()))
    nodes, weights, coarse = _rule(n, lam2, lmax, orders, tol)
    z, c = _contour()
    rhs = np.zeros((n, src.size), dtype=complex)
    rhs[src, np.arange(src.size)] = 1.0
    acc = {p: np.zeros((src.size, n)) for p in orders}
    for s_k, w_k in zip(nodes, weights, strict=True):
        kernel = np.zeros((n, src.size))
        for z_j, c_j in zip(z, c, strict=True):
            lu = spla.splu((s_k * csc + z_j * eye).tocsc(), permc_spec="COLAMD")
            kernel += (c_j * lu.solve(rhs)).real
        kernel = kernel.T - 1.0 / n  # K(s) = exp(-sL) - 11^T/N
        power = np.ones_like(kernel)
        for p in range(1, max(orders) + 1):
            power *= kernel
            if p in acc:
                acc[p] += w_k * power
    logger.debug("sparse G_p: %d nodes x %d shifted solves", nodes.size, z.size)
    return acc


def _pseudoinverse_rows(A, src: np.ndarray) -> np.ndarray:
    """Rows ``L^+[src, :]`` by one sparse LU of the grounded Laplacian."""
    n = A.shape[0]
    csc = sp.csc_matrix(A)
    ground = n - 1
    keep = np.arange(n - 1)
    lu = spla.splu(csc[keep][:, keep].tocsc())
    rhs = np.full((n - 1, src.size), -1.0 / n)  # e_s - 1/N sums to zero: consistent
    for j, s in enumerate(src):
        if s != ground:
            rhs[s, j] += 1.0
    x = np.zeros((n, src.size))
    x[keep] = lu.solve(rhs)
    x -= x.mean(axis=0)  # L^+ (e_s - 1/N) = L^+ e_s
    return x.T
