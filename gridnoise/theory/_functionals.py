"""Exact stationary cumulants of frequencies and line flows.

Both are linear functionals of the state of the linearised swing equations (paper
``eq:swinglin``), so, as for the angles (:func:`~gridnoise.theory.stationary_cumulants`),
``kappa_p(X) = sum_s c_p(s) int_0^inf h_{s,X}(u)^p du`` with the impulse response
``h_{s,X}`` of the functional ``X``:

* **frequency** ``delta f_i = theta_i' / 2 pi`` (Hz), absolute (not relative to a mean).
  With the angle response ``h = sum_k Y_ik X_ks phi_k(t)`` over *all* modes (the uniform
  rotation included) and ``phi_k = exp[-1/tau0, rho_k](t)``,
  ``phi_k' = rho_k phi_k + exp(-t/tau0)``, hence
  ``h' = sum_k rho_k Y_ik X_ks phi_k(t) + D1_is exp(-t/tau0)``,
  ``D1_is = [i = s, m_s = 0] / d_s`` (a first-order source's frequency follows its
  feed-in at once: ``d_s theta_s' = delta P_s - (L theta)_s``). The uniform rotation has
  ``rho = 0`` and contributes through ``D1`` only.
* **line flow** ``delta F_ij = b_ij cos(theta_i^0 - theta_j^0) (delta theta_i -
  delta theta_j) = -L_ij (delta theta_i - delta theta_j)`` (pu on the case's base),
  oriented from i to j: ``h_F = -L_ij (h_i - h_j)``, reference-free.
* **frequency derivative** ``delta f_i'`` (Hz/s, for Rice's formula): ``h'' = sum_k
  rho_k^2 Y_ik X_ks phi_k + D2_is exp(-t/tau0)`` with ``D2 = (A b)_theta``
  (``[i = s]/m_s`` at inertial nodes, ``-L_is/(d_i d_s)`` at first-order i and
  first-order s) plus ``D1 delta(t)``: its variance is finite exactly where ``D1 = 0``,
  i.e. everywhere but at first-order nodes carrying a source.

Routes, as for the angles: all ``m = 0``: the modes of ``D^{-1/2} L D^{-1/2}``
(``rho_k = -lambda~_k``); uniform ``m_i/d_i = mu`` (homogeneous m, d included): the same
modes, each a damped oscillator whose derivatives are taken pole by pole (``res_pm ->
rho_pm^k res_pm``; unsplit modes by the Leibniz rule ``(z^k e^{zt})[a, b, c]``), the
uniform rotation included as one more mode (it has ``rho+ = 0``, ``rho- = -1/mu``);
otherwise the state-space eigendecomposition (:func:`state_space_modes`). Flows use the
angle route of :func:`stationary_cumulants` unchanged.

Public functions (stable signatures, mirroring :func:`stationary_cumulants`):

* ``frequency_cumulants(L, m, d, sources, tau0, rates=None, orders=(2, 3, 4), *,
  source_cumulants=None, modes=None, system=None, tol=DEFAULT_TOL) -> {p: (N,) Hz^p}``
* ``frequency_derivative_variance(L, m, d, sources, tau0, rates=None, *,
  source_cumulants=None, modes=None, system=None, tol=DEFAULT_TOL) -> (N,) (Hz/s)^2``
  (``inf`` where infinite)
* ``flow_cumulants(L, m, d, sources, tau0, lines, rates=None, orders=(2, 3, 4), *,
  source_cumulants=None, modes=None, system=None, tol=DEFAULT_TOL) -> {p: (E,) pu^p}``
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
import scipy.sparse as sp

from ._cache import cached
from ._exact import (
    DEFAULT_TOL,
    _family,
    _integrate_powers,
    _rates,
    _uniform,
    _weighted_modes,
    correlate,
    damped_green_function,
    n_sources,
    parse_problem,
    quasi_static_cumulants,
)
from ._expdd import dd2, dd3
from ._modes import Modes
from ._response import (
    SecondOrderModes,
    StateSpaceSystem,
    first_order_modes,
    second_order_modes,
    state_space_family,
    state_space_modes,
)

__all__ = [
    "flow_coefficients",
    "flow_cumulants",
    "frequency_cumulants",
    "frequency_derivative_variance",
]

_TWO_PI = 2.0 * math.pi


def frequency_cumulants(
    L,
    m,
    d,
    sources,
    tau0: float,
    rates: Mapping | None = None,
    orders=(2, 3, 4),
    *,
    source_cumulants: Mapping | None = None,
    modes: Modes | None = None,
    system: StateSpaceSystem | None = None,
    tol: float = DEFAULT_TOL,
    correlation: float = 0.0,
) -> dict[int, np.ndarray]:
    """Exact stationary cumulants of the frequency deviation ``delta f_i = theta_i' / 2 pi``.

    Absolute frequencies (the whole grid's frequency deviation included), linearised
    dynamics (paper ``eq:swinglin``); for first-order nodes (``m_i = 0``) ``theta_i'`` is
    given by their equation of motion ``d_i theta_i' = delta P_i - (L delta theta)_i``.

    Parameters
    ----------
    L, m, d, sources, tau0, rates, orders, source_cumulants, modes, system, tol, correlation
        As for :func:`~gridnoise.theory.stationary_cumulants` (``modes`` is used when every
        ``m_i = 0`` or ``m_i / d_i`` is uniform; ``system`` forces the state-space route).

    Returns
    -------
    dict
        ``{p: ndarray (N,)}``, ``kappa_p(delta f_i)`` in Hz^p.

    Notes
    -----
    ``tau0 = inf`` (fixed ``kappa_p(delta P)``): a constant feed-in makes the whole grid
    drift at ``theta' = delta P / sum d``, so ``kappa_p = sum_s kappa_p(s) / (2 pi sum
    d)^p`` at every node (an injection pattern counts with its total ``sum_j V_js``).

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> k = frequency_cumulants(L, 0.0, 1.0, 0, np.inf, orders=(2,),
    ...                         source_cumulants={2: 1.0})
    >>> np.allclose(k[2], 1.0 / (2.0 * np.pi * 2.0) ** 2)
    True
    """
    A, m_arr, d_arr, src, orders, tau0 = parse_problem(L, m, d, sources, tau0, orders)
    src, rates, source_cumulants = correlate(
        src, A.shape[0], rates, source_cumulants, orders, correlation
    )
    if math.isinf(tau0):
        kap = quasi_static_cumulants(source_cumulants, rates, orders, n_sources(src))
        drift = 1.0 / (_TWO_PI * d_arr.sum())
        if src.ndim == 2:  # patterns: each source's total injection drifts the grid
            total = src.sum(axis=0)
            return {
                p: np.full(A.shape[0], float(np.sum(kap[p] * total**p)) * drift**p) for p in orders
            }
        return {p: np.full(A.shape[0], float(np.sum(kap[p])) * drift**p) for p in orders}
    c = _rates(rates, source_cumulants, orders, n_sources(src), tau0)
    family, direct = _derivative_family(A, m_arr, d_arr, src, tau0, modes, system, 1)
    acc = _integrate_powers(family, orders, tol, direct=direct, start=1.0)
    return {p: np.einsum("s,si->i", c[p], acc[p]) / _TWO_PI**p for p in orders}


def frequency_derivative_variance(
    L,
    m,
    d,
    sources,
    tau0: float,
    rates: Mapping | None = None,
    *,
    source_cumulants: Mapping | None = None,
    modes: Modes | None = None,
    system: StateSpaceSystem | None = None,
    tol: float = DEFAULT_TOL,
    correlation: float = 0.0,
) -> np.ndarray:
    """Stationary variance of ``d(delta f_i)/dt`` (Hz^2/s^2), for Rice's formula.

    Finite wherever node i's frequency has no instantaneous part, i.e. at inertial nodes
    and at first-order nodes without a source; ``inf`` at first-order source nodes, whose
    frequency follows the OU feed-in at once (an OU process is not differentiable).

    Parameters
    ----------
    L, m, d, sources, tau0, rates, source_cumulants, modes, system, tol, correlation
        As for :func:`frequency_cumulants` (only the second-order rates are used).

    Returns
    -------
    ndarray, shape (N,)
        ``Var(delta f_i')`` in Hz^2 / s^2; ``inf`` where infinite; 0 everywhere for
        ``tau0 = inf`` (a static feed-in).
    """
    A, m_arr, d_arr, src, _, tau0 = parse_problem(L, m, d, sources, tau0, (2,))
    src, rates, source_cumulants = correlate(
        src, A.shape[0], rates, source_cumulants, (2,), correlation
    )
    direct1 = _instantaneous(m_arr, d_arr, src)
    if math.isinf(tau0):  # a static feed-in: nothing moves
        quasi_static_cumulants(source_cumulants, rates, (2,), n_sources(src))
        return np.zeros(A.shape[0])
    c = _rates(rates, source_cumulants, (2,), n_sources(src), tau0)[2]
    family, direct2 = _derivative_family(A, m_arr, d_arr, src, tau0, modes, system, 2)
    acc = _integrate_powers(family, (2,), tol, direct=direct2, start=1.0)
    var = np.einsum("s,si->i", c, acc[2]) / _TWO_PI**2
    infinite = np.any((direct1 != 0) & (c[None, :] != 0), axis=1)
    return np.where(infinite, np.inf, var)


def flow_coefficients(L, lines) -> np.ndarray:
    """``b_ij cos(theta_i^0 - theta_j^0) = -L_ij`` of each line (pu), from the Laplacian.

    Parameters
    ----------
    L : ndarray or sparse, shape (N, N)
        Laplacian at the operating point, pu.
    lines : array_like of int, shape (E, 2)
        ``(from, to)`` node indices of each (merged) branch.

    Returns
    -------
    ndarray, shape (E,)
        pu (per rad of angle difference).
    """
    ends = _as_lines(lines, L.shape[0])
    A = L.tocsr() if sp.issparse(L) else np.asarray(L, dtype=float)
    coef = -np.asarray(A[ends[:, 0], ends[:, 1]], dtype=float).ravel()
    return coef


def flow_cumulants(
    L,
    m,
    d,
    sources,
    tau0: float,
    lines,
    rates: Mapping | None = None,
    orders=(2, 3, 4),
    *,
    source_cumulants: Mapping | None = None,
    modes: Modes | None = None,
    system: StateSpaceSystem | None = None,
    tol: float = DEFAULT_TOL,
    correlation: float = 0.0,
) -> dict[int, np.ndarray]:
    """Exact stationary cumulants of the line-flow deviations ``delta F_ij`` (pu).

    ``delta F_ij = b_ij cos(theta_i^0 - theta_j^0) (delta theta_i - delta theta_j)``, the
    linear part of the flow ``b_ij sin(theta_i - theta_j)`` from i to j, with
    ``b_ij cos(...) = -L_ij`` (:func:`flow_coefficients`); reference-free.

    Parameters
    ----------
    L, m, d, sources, tau0, rates, orders, source_cumulants, modes, system, tol, correlation
        As for :func:`~gridnoise.theory.stationary_cumulants`.
    lines : array_like of int, shape (E, 2)
        ``(from, to)`` node indices (0-based) of each branch; the orientation sets the
        sign of odd cumulants.

    Returns
    -------
    dict
        ``{p: ndarray (E,)}``, ``kappa_p(delta F)`` in pu^p.

    Notes
    -----
    ``tau0 = inf``: ``kappa_p = sum_s kappa_p(s) [-L_ij (G~_1(s, i) - G~_1(s, j))]^p`` with
    :func:`damped_green_function` ``G~_1``; with one source the standardized cumulants are
    those of the feed-in, the odd ones with the sign of ``-L_ij (G~_1_i - G~_1_j)``.
    """
    A, m_arr, d_arr, src, orders, tau0 = parse_problem(L, m, d, sources, tau0, orders)
    ends = _as_lines(lines, A.shape[0])
    coef = flow_coefficients(A, ends)
    src, rates, source_cumulants = correlate(
        src, A.shape[0], rates, source_cumulants, orders, correlation
    )
    if math.isinf(tau0):
        kap = quasi_static_cumulants(source_cumulants, rates, orders, n_sources(src))
        g = damped_green_function(A, d_arr, src)
        flow = coef[None, :] * (g[:, ends[:, 0]] - g[:, ends[:, 1]])
        return {p: np.einsum("s,se->e", kap[p], flow**p) for p in orders}
    c = _rates(rates, source_cumulants, orders, n_sources(src), tau0)
    family = _family(A, m_arr, d_arr, src, tau0, modes, system)
    y = family.Y
    family = dataclasses.replace(family, Y=coef[:, None] * (y[ends[:, 0]] - y[ends[:, 1]]))
    acc = _integrate_powers(family, orders, tol)
    return {p: np.einsum("s,se->e", c[p], acc[p]) for p in orders}


# ------------------------------------------------------------------------------ helpers


def _as_lines(lines, n: int) -> np.ndarray:
    ends = np.asarray(lines)
    if ends.ndim != 2 or ends.shape[1] != 2 or ends.dtype.kind not in "iu":
        raise ValueError(f"lines must be an (E, 2) array of node indices, got shape {ends.shape}")
    if ends.size and (ends.min() < 0 or ends.max() >= n or np.any(ends[:, 0] == ends[:, 1])):
        raise ValueError(f"lines must join two different nodes in 0..{n - 1}")
    return ends.astype(np.intp)


def _derivative_family(A, m, d, src, tau0, modes, system, k):
    """Response family of the k-th time derivative of the absolute angles (k = 1, 2) and
    its ``exp(-t/tau0)`` term ``direct`` (N, S) or None (1/s^k per unit feed-in)."""
    if system is None and np.all(m > 0) and _uniform(m / d):
        modes, scale = _weighted_modes(A, d, modes)
        return _second_order_derivative(modes, scale, float(np.mean(m / d)), tau0, src, k), None
    if system is None and not np.any(m > 0):
        modes, scale = _weighted_modes(A, d, modes)
        family = first_order_modes(modes, scale, tau0, src)
        y_abs = modes.eigenvectors / np.sqrt(scale * modes.weights)[:, None]
        rho = -family.rate
    else:
        if system is None:
            system = cached("state_space", state_space_modes, A, m, d)
        if system.mean_row is None:
            raise ValueError("system: lacks mean_row; compute it with state_space_modes")
        family = state_space_family(system, tau0, src)
        y_abs, rho = system.Y + system.mean_row[None, :], system.rho
    direct = _instantaneous(m, d, src)
    if k == 2:
        direct = _instantaneous_derivative(A, m, d, src) - direct / tau0
    return dataclasses.replace(family, Y=y_abs * (rho**k)[None, :]), direct


@dataclasses.dataclass(frozen=True, eq=False)
class _SecondOrderDerivative(SecondOrderModes):
    """k-th derivative of :class:`SecondOrderModes` responses (residues already scaled)."""

    order: int = 1

    def full(self, t, idx):
        a = -self.r0
        b, c = self.rho_plus[idx][None, :], self.rho_minus[idx][None, :]
        tt = t[:, None]
        out = a**self.order * dd3(a, b, c, tt) + (a + b if self.order == 2 else 1.0) * dd2(b, c, tt)
        if self.order == 2:
            out = out + np.exp(c * tt)
        return out.real / self.mu


def _second_order_derivative(modes: Modes, scale, mu, tau0, src, k):
    """:class:`SecondOrderModes` of ``d^k theta / dt^k`` (absolute), the rotation included."""
    w = modes.weights
    zero = np.sqrt(w) / np.linalg.norm(np.sqrt(w))
    full = Modes(
        eigenvalues=np.concatenate([[0.0], modes.eigenvalues]),
        eigenvectors=np.column_stack([zero, modes.eigenvectors]),
        weights=w,
        laplacian_diagonal=modes.laplacian_diagonal,
    )
    with np.errstate(divide="ignore"):  # the rotation's unsplit bound (replaced below)
        fam = second_order_modes(full, scale, mu, tau0, src)
    rp, rm, r0 = fam.rho_plus, fam.rho_minus, fam.r0
    res_p, res_m = fam.res_plus * rp**k, fam.res_minus * rm**k
    osc = rp.imag > 0
    rotation = rp == 0  # the pole the derivative removes
    # unsplit: |d^k/dt^k| of the response <= the response's bound times the largest pole^k;
    # the rotation's v = c' obeys mu v' + v = exp(-t/tau0): |v| <= 1, |v'| <= 1/mu
    special_bound = np.where(
        rotation,
        mu ** (1.0 - k),
        fam.bound * np.maximum(np.maximum(np.abs(rp), np.abs(rm)), r0) ** k,
    )
    bound = np.where(
        fam.special,
        special_bound,
        np.where(osc, 2.0 * np.abs(res_p), np.abs(res_p) + np.abs(res_m)),
    )
    decay = np.where(rotation, np.where(fam.special, np.minimum(-rm.real, r0), -rm.real), fam.decay)
    return _SecondOrderDerivative(
        **{f.name: getattr(fam, f.name) for f in dataclasses.fields(fam)}
        | dict(
            Y=full.eigenvectors / np.sqrt(scale * w)[:, None],
            res_plus=res_p,
            res_minus=res_m,
            r0_residue=fam.r0_residue * (-r0) ** k,
            bound=bound,
            decay=decay,
            order=k,
        )
    )


def _instantaneous(m, d, src) -> np.ndarray:
    """``D1`` (N, S): the jump of ``theta_i'`` per unit feed-in at s (pu^-1 s^-1)."""
    if src.ndim == 2:  # patterns: what each first-order node receives, / d_i
        return np.where(m == 0, 1.0 / d, 0.0)[:, None] * src
    out = np.zeros((m.size, src.size))
    first = m[src] == 0
    out[src[first], np.flatnonzero(first)] = 1.0 / d[src[first]]
    return out


def _instantaneous_derivative(A, m, d, src) -> np.ndarray:
    """``D2`` (N, S): the jump of ``theta_i''`` per unit feed-in at s (pu^-1 s^-2)."""
    if src.ndim == 2:  # patterns: the same map, linear in the injection
        first = m == 0
        direct = np.where(first, 1.0 / d, 0.0)[:, None] * src  # D1
        out = np.zeros_like(src)
        out[first] = -(A @ direct)[first] / d[first, None]
        out[~first] = src[~first] / m[~first, None]
        return out
    n = m.size
    dense = A[:, src].toarray() if sp.issparse(A) else np.asarray(A)[:, src]
    out = np.zeros((n, src.size))
    first_node = m == 0
    first_src = m[src] == 0
    out[first_node] = -dense[first_node] / d[first_node, None]
    out[:, ~first_src] = 0.0
    out[:, first_src] /= d[src[first_src]][None, :]
    inertial = ~first_src
    out[src[inertial], np.flatnonzero(inertial)] = 1.0 / m[src[inertial]]
    return out
