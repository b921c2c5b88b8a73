"""The reference paper's closed forms, as published (equations named by their LaTeX labels).

Each function evaluates one printed formula for a single source ``i0`` at every node
``i``, from the modes of the (unweighted) Laplacian. Where a formula is stated for the
Kuramoto model (``m = 0``, ``d = 1``) a damping ``d`` argument applies the exact rescaling
``t -> t/d`` (``lambda -> lambda/d``, ``sigma -> sigma/d``); ``d = 1`` is the printed form.

Which forms hold (see ``docs/theory.md`` for worked numbers):

* p = 2 forms (``eq:varshort``, ``eq:variance``, ``eq_moments_SM``, ``eq_moments``) are exact
  for any OU noise, Lévy-driven included;
* the p >= 3 short-``tau0`` forms assume the paper's correlators ``eq:3pcorr`` and
  ``eq:4pcorr`` (a product of ``exp(-|t_k - t_l|/tau0)`` over all pairs), whose white-noise
  prefactors are ``p!/((p-1)!)^2`` = 3/2 (p = 3), 2/3 (p = 4). ``eq:skew``,
  ``eq:skew_coupled`` and ``eq:kurtosis_coupled`` are consistent with that kernel;
  ``eq:kurts`` (prefactor 1, no ``a_3``) and ``eq:skewness`` (prefactor 1) are not. An OU
  process driven by independent increments, the paper's own simulated noise included, has
  prefactor ``p`` instead (:func:`gridnoise.theory.short_tau_cumulant`);
* ``eq_momentsM`` is misprinted (:func:`gridnoise.theory.multisource_moments` is the
  correct form).

Cost: ``G_p``-based forms use :func:`gridnoise.theory.green_function`; pair sums are
O(N^3), triple sums (``eq:skew``, ``eq:skewness``) O(N^4) — small networks only.
"""

from __future__ import annotations

import numpy as np

from ._green import green_functions
from ._modes import Modes, as_laplacian, laplacian_modes

__all__ = [
    "eq_grth",
    "eq_kurtosis_coupled",
    "eq_kurts",
    "eq_moments",
    "eq_moments_SM",
    "eq_momentsM",
    "eq_skew",
    "eq_skew_coupled",
    "eq_skewness",
    "eq_variance",
    "eq_varshort",
]

#: Largest N for the O(N^4) triple modal sums.
TRIPLE_SUM_MAX_NODES = 120


def _modes(L) -> Modes:
    if isinstance(L, Modes):
        if L.is_weighted:
            raise ValueError("the published forms need the modes of L itself (unweighted)")
        return L
    return laplacian_modes(as_laplacian(L))


def _mode_weights(modes: Modes, source: int) -> np.ndarray:
    """``w[i, alpha] = u_{alpha,i0} u_{alpha,i}``, shape (N, K)."""
    U = modes.eigenvectors
    return U * U[int(source)][None, :]


def _pair_sum(w: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """``sum_{alpha,beta} w[i,alpha] w[i,beta] kernel[alpha,beta]`` for every i."""
    return np.einsum("ia,ia->i", w @ kernel, w)


def _triple_sum(w: np.ndarray, kernel_fn, lam: np.ndarray) -> np.ndarray:
    """``sum_{abc} w_a w_b w_c k(la, lb, lc)`` for every i, O(N K^3)."""
    if lam.size + 1 > TRIPLE_SUM_MAX_NODES:
        raise ValueError(f"triple modal sums are O(N^4): N <= {TRIPLE_SUM_MAX_NODES} only")
    la, lb, lc = np.meshgrid(lam, lam, lam, indexing="ij")
    kernel = kernel_fn(la, lb, lc)
    return np.einsum("ia,ib,ic,abc->i", w, w, w, kernel, optimize=True)


def eq_moments(L, source: int, sigma: float, a_p: float, p: int) -> np.ndarray:
    """Long-``tau0`` cumulants, paper ``eq_moments`` (``eq:varlong`` for p = 2).

    ``lim_{tau0->inf} <delta theta_i^p>_c = a_p (sigma G_1(i0, i))^p`` with
    ``G_1 = sum_alpha u_{alpha,i0} u_{alpha,i} / lambda_alpha = L^+`` (``a_2 = 1``).
    Exact for uniform damping (for non-uniform d see
    :func:`gridnoise.theory.damped_green_function`).

    Parameters
    ----------
    L : ndarray, sparse or Modes
        Laplacian (pu) or its :func:`laplacian_modes`.
    source : int
        ``i0``.
    sigma : float
        Standard deviation of ``delta P``, pu.
    a_p : float
        Standardized cumulant of ``delta P`` (``a_3`` skewness, ``a_4`` excess kurtosis).
    p : int
        Order.

    Returns
    -------
    ndarray (N,)
        rad^p.
    """
    modes = _modes(L)
    g1 = green_functions(modes, source, (1,))[1]
    return a_p * (sigma * g1) ** p


def eq_varshort(L, source: int, sigma: float, tau0: float, m: float, d: float) -> np.ndarray:
    """Short-``tau0`` variance with homogeneous inertia, paper ``eq:varshort``.

    ``2 sigma^2 tau0 sum_{alpha,beta>=2} u_{a,i0} u_{b,i0} u_{a,i} u_{b,i} /
    (d (lambda_a + lambda_b) + m (lambda_a - lambda_b)^2 / (2 d))``. Its kernel equals
    ``int_0^inf g_a g_b dt`` for the oscillator responses ``g``: exact as ``tau0 -> 0``.

    Parameters
    ----------
    L : ndarray, sparse or Modes
    source : int
    sigma : float
        pu.
    tau0 : float
        s.
    m, d : float
        Homogeneous inertia (pu s^2) and damping (pu s).

    Returns
    -------
    ndarray (N,)
        rad^2.
    """
    modes = _modes(L)
    lam = modes.eigenvalues
    la, lb = lam[:, None], lam[None, :]
    kernel = 1.0 / (d * (la + lb) + m * (la - lb) ** 2 / (2.0 * d))
    return 2.0 * sigma**2 * tau0 * _pair_sum(_mode_weights(modes, source), kernel)


def eq_kurts(L, source: int, sigma: float, tau0: float, d: float) -> np.ndarray:
    """Short-``tau0`` third moment for ``m = 0``, paper ``eq:kurts``, as printed.

    ``sigma^3 tau0^2 sum_{abc} prod u u / (d^2 (lambda_a + lambda_b + lambda_c))
    = sigma^3 tau0^2 G_3 / d^2`` — printed without ``a_3`` and with prefactor 1; the
    paper's own kernel gives ``3/2 a_3`` (``eq:skew_coupled``), a Lévy-driven OU ``3 a_3``.

    Returns
    -------
    ndarray (N,)
        rad^3.
    """
    modes = _modes(L)
    g3 = green_functions(modes, source, (3,))[3]
    return sigma**3 * tau0**2 * g3 / d**2


def eq_skew_coupled(L, source: int, sigma: float, a3: float, tau0: float, d: float = 1.0):
    """Short-``tau0`` skewness (third cumulant), Kuramoto, Supplement ``eq:skew_coupled``.

    ``(3/2) a_3 sigma^3 tau0^2 G_3`` (printed for d = 1; ``G_3 / d^2`` for general d).
    Exact under the paper's kernel ``eq:3pcorr``; a Lévy-driven OU gives 3 instead of 3/2.

    Returns
    -------
    ndarray (N,)
        rad^3.
    """
    modes = _modes(L)
    g3 = green_functions(modes, source, (3,))[3]
    return 1.5 * a3 * sigma**3 * tau0**2 * g3 / d**2


def eq_kurtosis_coupled(L, source: int, sigma: float, a4: float, tau0: float, d: float = 1.0):
    """Short-``tau0`` fourth cumulant, Kuramoto, Supplement ``eq:kurtosis_coupled``.

    ``(2/3) a_4 sigma^4 tau0^3 G_4`` (printed for d = 1; ``G_4 / d^3`` for general d).
    Exact under the paper's kernel ``eq:4pcorr``; a Lévy-driven OU gives 4 instead of 2/3.

    Returns
    -------
    ndarray (N,)
        rad^4.
    """
    modes = _modes(L)
    g4 = green_functions(modes, source, (4,))[4]
    return (2.0 / 3.0) * a4 * sigma**4 * tau0**3 * g4 / d**3


def eq_skewness(L, source: int, sigma: float, a3: float, tau0: float, m: float, d: float):
    """Short-``tau0`` third cumulant with homogeneous inertia, Supplement ``eq:skewness``.

    ``a_3 sigma^3 tau0^2 sum_{abc} prod u u (8 m d^2 Lambda + 24 d^4 - 2 m^2 Q) /
    (A + B + C + D)`` with ``Lambda = lambda_a + lambda_b + lambda_c``, ``Q`` and ``A..D``
    as printed. The kernel equals ``int g_a g_b g_c dt`` exactly, so the form has the
    right structure but the prefactor 1 (paper kernel: 3/2, Lévy-driven OU: 3). O(N^4).

    Returns
    -------
    ndarray (N,)
        rad^3.
    """
    modes = _modes(L)

    def kernel(la, lb, lc):
        q = la**2 + lb**2 + lc**2 - 2.0 * (la * lb + la * lc + lb * lc)
        lam = la + lb + lc
        num = 8.0 * m * d**2 * lam + 24.0 * d**4 - 2.0 * m**2 * q
        a = (
            4.0
            * m
            * d**4
            * (7 * la**2 + 7 * lb**2 + 7 * lc**2 + 2 * la * lb + 2 * lb * lc + 2 * la * lc)
        )
        b = (
            2.0
            * m**2
            * d**2
            * (
                -5 * la**2 * lb
                - 5 * la**2 * lc
                + 5 * la**3
                - 5 * la * lb**2
                + 42 * la * lb * lc
                - 5 * la * lc**2
                - 5 * lb**2 * lc
                + 5 * lb**3
                - 5 * lb * lc**2
                + 5 * lc**3
            )
        )
        c = 24.0 * d**6 * lam
        dd = m**3 * q**2
        return num / (a + b + c + dd)

    w = _mode_weights(modes, source)
    return a3 * sigma**3 * tau0**2 * _triple_sum(w, kernel, modes.eigenvalues)


def eq_skew(L, source: int, sigma: float, a3: float, tau0: float, d: float = 1.0):
    """Finite-``tau0`` third cumulant, Kuramoto, Supplement ``eq:skew``.

    ``a_3 sigma^3 sum_{abc} prod u u / Lambda * [(1/(l_a + 2r) + 1/(l_b + 2r)) /
    (l_a + l_b + 2r) + (a,c) + (b,c)]``, ``r = 1/tau0`` (printed for d = 1). It is the
    exact third cumulant under the paper's kernel ``eq:3pcorr``. O(N^4).

    Returns
    -------
    ndarray (N,)
        rad^3.
    """
    modes = _modes(L)
    r = 1.0 / tau0

    def kernel(la, lb, lc):
        def pair(x, y):
            return (1.0 / (x + 2 * r) + 1.0 / (y + 2 * r)) / (x + y + 2 * r)

        return (pair(la, lb) + pair(la, lc) + pair(lb, lc)) / (la + lb + lc)

    w = _mode_weights(modes, source)
    lam = modes.eigenvalues / d
    return a3 * (sigma / d) ** 3 * _triple_sum(w, kernel, lam)


def eq_variance(L, source: int, sigma: float, tau0: float, d: float = 1.0) -> np.ndarray:
    """Finite-``tau0`` variance, Kuramoto (m = 0), Supplement ``eq:variance``.

    ``sigma^2 sum_ab w_a w_b / ((l_a + r)(l_b + r)) + 2 sigma^2 r sum_ab w_a w_b /
    ((l_a + l_b)(l_a + r)(l_b + r))``, ``r = 1/tau0``, ``w_a = u_{a,i0} u_{a,i}`` (printed
    for d = 1). Exact for OU noise.

    Returns
    -------
    ndarray (N,)
        rad^2.
    """
    modes = _modes(L)
    r = 1.0 / tau0
    lam = modes.eigenvalues / d
    la, lb = lam[:, None], lam[None, :]
    kernel = (1.0 + 2.0 * r / (la + lb)) / ((la + r) * (lb + r))
    return (sigma / d) ** 2 * _pair_sum(_mode_weights(modes, source), kernel)


def eq_moments_SM(L, source: int, sigma: float, tau0: float, m: float, d: float) -> np.ndarray:
    """Finite-``tau0`` variance with homogeneous inertia, Supplement ``eq_moments_SM``.

    The printed kernel in ``gamma = d/m``, multiplied through by ``m`` (identical
    algebra) so that ``m -> 0`` is regular and reproduces ``eq:variance``:

    ``tau0 [tau0^3 (2 d^2 S + m D^2) + 2 d tau0^2 (2 d^2 + m S) + 8 d^2 m tau0 + 4 d m^2] /
    [(2 d^2 S + m D^2)(d tau0 + l_a tau0^2 + m)(d tau0 + l_b tau0^2 + m)]``,
    ``S = l_a + l_b``, ``D = l_a - l_b``. Exact for OU noise.

    Returns
    -------
    ndarray (N,)
        rad^2.
    """
    modes = _modes(L)
    la, lb = modes.eigenvalues[:, None], modes.eigenvalues[None, :]
    s, q = la + lb, (la - lb) ** 2
    core = 2.0 * d**2 * s + m * q
    num = tau0 * (
        tau0**3 * core
        + 2.0 * d * tau0**2 * (2.0 * d**2 + m * s)
        + 8.0 * d**2 * m * tau0
        + 4.0 * d * m**2
    )
    den = core * (d * tau0 + la * tau0**2 + m) * (d * tau0 + lb * tau0**2 + m)
    return sigma**2 * _pair_sum(_mode_weights(modes, source), num / den)


def eq_momentsM(L, sources, sigma: float) -> np.ndarray:
    """Multi-source fourth *moment*, paper ``eq_momentsM``, exactly as printed.

    ``sum_{i0} (sigma G_1(i0, i))^4 + 3 sum_{i0 < j0} (sigma G_1(i0, i))^2 (sigma G_1(j0, i))^2``.
    Misprinted: labelled ``tau0 -> 0`` but built from ``G_1`` (the ``tau0 -> inf`` kernel);
    the first term lacks ``a_4 + 3``, the pairing term needs 6. Its ratio to
    ``<theta^2>^2`` tends to 3/2, not 3, for many equal sources. Use
    :func:`gridnoise.theory.multisource_moments`.

    Returns
    -------
    ndarray (N,)
        rad^4.
    """
    modes = _modes(L)
    g = sigma * green_functions(modes, np.atleast_1d(sources), (1,))[1]
    sq = g**2
    pairs = 0.5 * (sq.sum(axis=0) ** 2 - (sq**2).sum(axis=0))  # sum_{s<t} sq_s sq_t
    return (g**4).sum(axis=0) + 3.0 * pairs


def eq_grth(omega_row: np.ndarray, centrality: np.ndarray, kirchhoff: float, source: int):
    """Green's function from resistance metrics, paper ``eq:grth``.

    ``G_1(i0, i) = -1/2 [Omega_{i0 i} - C_1^-1(i0) - C_1^-1(i) + 2 Kf_1 / n^2]``.

    Parameters
    ----------
    omega_row : ndarray (N,)
        Resistance distances ``Omega_{i0, i}``, pu^-1 (:func:`gridnoise.network.resistance_distance`).
    centrality : ndarray (N,)
        Resistance centralities ``C_1(i) = (n^-1 sum_j Omega_ij)^-1``, pu
        (:func:`gridnoise.network.resistance_centrality`).
    kirchhoff : float
        ``Kf_1 = sum_{i<j} Omega_ij``, pu^-1 (:func:`gridnoise.network.kirchhoff_index`).
    source : int
        ``i0``.

    Returns
    -------
    ndarray (N,)
        ``G_1(i0, i) = L^+_{i0 i}``, pu^-1.
    """
    n = omega_row.size
    inv_c = 1.0 / np.asarray(centrality, dtype=float)
    return -0.5 * (np.asarray(omega_row) - inv_c[source] - inv_c + 2.0 * kirchhoff / n**2)
