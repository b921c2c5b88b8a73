"""Exact stationary cumulants of the linearised swing dynamics under Lévy-driven OU noise.

Each source s carries ``d delta P_s = -delta P_s dt / tau0 + dZ_s`` with ``Z_s`` independent
Lévy processes of cumulant rates ``c_p(s)`` (``kappa_p(Z_s(t)) = c_p t``; stationary
``kappa_p(delta P_s) = c_p tau0 / p``). The stationary angle deviation of node i relative
to the network mean is a linear functional of the ``Z_s``, whence (Campbell's theorem)

``kappa_p(delta theta_i) = sum_s c_p(s) int_0^inf h_{s,i}(u)^p du``

with ``h_{s,i}`` the impulse response of :mod:`._response`. The integral is a time
quadrature (a modal sum would be O(N^p)).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Mapping

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._cache import cached
from ._correlation import check_correlation, correlated_problem
from ._kernels import mode_amplitudes, power_sums
from ._modes import Modes, as_laplacian, laplacian_modes
from ._quadrature import (
    GL_NODES,
    MAX_PHASE,
    QuadratureCostError,
    SampleBlock,
    chebyshev_points,
    chebyshev_resampling,
    gauss_legendre_panels,
    log_trapezoid,
    oscillatory_breaks,
    points_for_reach,
    sampling_blocks,
    trapezoid_step,
)
from ._reference import AngleReference, reference_weights
from ._response import (
    StateSpaceSystem,
    first_order_modes,
    second_order_modes,
    state_space_family,
    state_space_modes,
)

__all__ = [
    "DEFAULT_TOL",
    "damped_green_function",
    "quadrature_panels_bound",
    "standardize",
    "stationary_cumulants",
]

logger = logging.getLogger(__name__)

#: Default relative accuracy of :func:`stationary_cumulants`.
DEFAULT_TOL = 1e-8
#: Analyticity half-width used for the log-trapezoid rule on responses (rad).
_RESPONSE_STRIP = 1.2
#: Responses whose oscillations satisfy ``omega/decay <= cot(strip)`` use the trapezoid.
_MAX_OSCILLATION = 1.0 / math.tan(_RESPONSE_STRIP)
#: The trapezoid step targets ``tol * _TRAPEZOID_SAFETY`` of the largest node's integral, so
#: that nodes with ~1e3 smaller cumulants still get ``tol`` (costs ~30% more nodes).
_TRAPEZOID_SAFETY = 1e-3
_BLOCK_ELEMENTS = 2**22
#: Fewest rows (sampled times x sources) of one response product where they fit: a
#: ``(64, K) @ (K, N)`` product ran at 0.85 of the rate of a ``(1024, K)`` one on GB
#: (single-threaded OpenBLAS), 256 rows at 0.97.
_GEMM_ROWS = 256
#: Octave bands of the modes' pole moduli, each sampled at as few Chebyshev points as it
#: needs (:func:`_integrate_group`): on GB at tau0 = 0.2 s, 8 bands cut the GEMMs' flops
#: to 0.50 of one band (4 bands: 0.80; 12: 0.51).
_BANDS = 8
#: A band is sampled at ``m < n`` points of a block only if that saves more than this
#: many times the flops of its resampling, ``(n - m) k > _RESAMPLE_COST n m`` (k live
#: modes). On GB at tau0 = 0.2 s (10 sources, one run) 0.5, 1, 2 and 4 gave 0.463,
#: 0.459, 0.482 and 0.502 matmuls per source: the resampling's thin products (inner
#: dimension m) run slower than the GEMMs, the GEMMs' flops grow as it rises.
_RESAMPLE_COST = 1.0
#: Elements of one slice of interpolated values and their powers (kept in a core's cache).
_CACHE_ELEMENTS = 2**17
#: Interpolation error of the sampled response, relative to ``tol`` (node-relative scale).
_INTERPOLATION_SAFETY = 1e-4
#: Below this interpolation accuracy (near rounding) the response is evaluated at every node.
_INTERPOLATION_FLOOR = 1e-13
_UNIFORM_RTOL = 1e-12
#: Grids from this many nodes on integrate each source on its own rule
#: (:func:`_integrate_powers`).
_PER_SOURCE_NODES = 512


def stationary_cumulants(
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
    angle_reference: AngleReference | str = AngleReference.MEAN,
    correlation: float = 0.0,
) -> dict[int, np.ndarray]:
    """Exact stationary cumulants ``kappa_p(delta theta_i)`` of the linearised swing equations.

    ``M delta theta'' + D delta theta' = delta P - L delta theta`` (paper ``eq:swinglin``),
    ``delta P_s`` independent OU processes driven by Lévy processes (the well-posed
    noise; cf. paper ``eq:moments`` for p = 2),
    ``kappa_p(delta theta_i) = sum_s c_p(s) int_0^inf h_{s,i}(u)^p du``.
    Angles are relative to the network mean.

    Parameters
    ----------
    L : ndarray or scipy sparse matrix, shape (N, N)
        Laplacian at the operating point, pu.
    m : float or array_like (N,)
        Inertia ``m_i >= 0``, pu s^2 (``m_i = 0``: first-order node).
    d : float or array_like (N,)
        Damping ``d_i > 0``, pu s.
    sources : int, array_like of int, or ndarray (N, S) of float
        Source nodes (0-based); repeated entries are independent sources at one node.
        Or injection patterns: column s is the feed-in (pu per pu of ``delta P_s``) that
        source s puts at each node, e.g. a common factor at several buses at once.
    tau0 : float
        Correlation time of the feed-in noise, s; ``np.inf`` gives the quasi-static limit.
    rates : mapping {p: c_p}, optional
        Cumulant rates of the driving Lévy processes, pu^p / s (scalars or one per
        source), e.g. ``LevyNoise.rates``: ``c2 = 2 sigma^2/tau0``, ``c3 = 3 a3 sigma^3/tau0``,
        ``c4 = 4 a4 sigma^4/tau0``. Exactly one of ``rates`` and ``source_cumulants``.
    orders : iterable of int
        Cumulant orders ``p >= 2``.
    source_cumulants : mapping {p: kappa_p(delta P)}, optional
        Stationary cumulants of the feed-in, pu^p (``c_p = p kappa_p / tau0``). Required
        for ``tau0 = inf``, where ``c_p -> 0`` at fixed stationary statistics.
    modes : Modes, optional
        Precomputed :func:`laplacian_modes` (weights proportional to ``d``, or unweighted
        for uniform ``d``), reused across calls. Used when ``m = 0`` or ``m/d`` is uniform.
        If omitted (and for ``system``), the eigendecomposition is computed and kept in a
        small per-process cache keyed by the input bytes (N <= 5,000), so repeated calls
        on one grid and profile (sweep jobs) pay for it once.
    system : StateSpaceSystem, optional
        Precomputed :func:`state_space_modes` of (L, m, d); if given, the general
        state-space route is used whatever m and d.
    tol : float
        Relative accuracy target of the time quadrature (see Notes).
    angle_reference : AngleReference or {'mean', 'inertia'}
        What the angles are relative to (:func:`reference_weights`): the plain network
        mean (default; results bit-identical to before the option existed) or the centre
        of inertia (weights ``m``, or ``d`` where ``sum m = 0``).
    correlation : float
        rho in [0, 1): the sources' feed-in ``delta P_s = sqrt(rho) C + sqrt(1 - rho)
        I_s`` shares a common factor C (:mod:`gridnoise.theory._correlation`); ``rates``
        or ``source_cumulants`` still describe each source's marginal ``delta P_s`` and
        must be the same for every source. 0 (default): independent sources.

    Returns
    -------
    dict
        ``{p: ndarray (N,)}``, ``kappa_p`` in rad^p.

    Notes
    -----
    *Routes.* ``m = 0`` everywhere, or ``m_i / d_i`` uniform (homogeneous m, d included):
    modes of ``D^{-1/2} L D^{-1/2}`` and closed-form per-mode responses (divided
    differences of ``exp``, stable at resonance ``tau0 lambda~ = 1`` and at critical
    damping). Otherwise: the eigendecomposition of the first-order system (states: all
    angles, inertial frequencies), whose error is ``~ eps * cond(V)`` (logged when large).

    *Quadrature.* Real-exponential responses: trapezoid in ``ln t`` (error geometric in
    ``1/h``; the step-``2h`` sub-rule gives an estimate, logged). Oscillating responses:
    composite 20-point Gauss-Legendre, panels capped at 28 rad of the fastest live
    oscillation (times the order p), a mode dropping out once its node-relative
    amplitude bound falls below ``tol``. The error is about ``tol`` relative to
    ``int |h|^p`` at each node.

    *Limits.* ``tau0 -> inf`` at fixed ``kappa_p(delta P)``: ``kappa_p -> sum_s kappa_p(s)
    G~_1(s, i)^p`` with ``G~_1 = L^+ (e_s - d / sum d)`` (:func:`damped_green_function`;
    ``= G_1`` of paper ``eq_moments`` for uniform d). ``tau0 -> 0`` with ``m = 0``,
    uniform d: ``kappa_p -> p a_p sigma^p tau0^{p-1} d^{1-p} G_p``.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[1.0, -1.0], [-1.0, 1.0]])
    >>> k = stationary_cumulants(L, 0.0, 1.0, 0, np.inf, orders=(2,),
    ...                          source_cumulants={2: 1.0})
    >>> np.round(k[2], 6)  # (L^+_{0i})^2 = (1/4)^2
    array([0.0625, 0.0625])
    """
    A, m_arr, d_arr, src, orders, tau0 = parse_problem(L, m, d, sources, tau0, orders)
    src, rates, source_cumulants = correlate(
        src, A.shape[0], rates, source_cumulants, orders, correlation
    )
    weights = reference_weights(m_arr, d_arr, angle_reference)
    if math.isinf(tau0):
        kap = quasi_static_cumulants(source_cumulants, rates, orders, n_sources(src))
        g = damped_green_function(A, d_arr, src)
        if weights is not None:
            g = g - (g @ weights)[:, None]
        return {p: np.einsum("s,si->i", kap[p], g**p) for p in orders}
    c = _rates(rates, source_cumulants, orders, n_sources(src), tau0)
    family = _family(A, m_arr, d_arr, src, tau0, modes, system)
    if weights is not None:
        family = dataclasses.replace(family, Y=family.Y - weights @ family.Y)
    acc = _integrate_powers(family, orders, tol)
    return {p: np.einsum("s,si->i", c[p], acc[p]) for p in orders}


def parse_problem(L, m, d, sources, tau0, orders):
    """Validated ``(A, m, d, sources, orders, tau0)`` of a cumulant problem."""
    A = as_laplacian(L)
    n = A.shape[0]
    m_arr, d_arr = _node_parameters(m, d, n)
    src = _as_sources(sources, n)
    orders = tuple(sorted({int(p) for p in orders}))
    if not orders or min(orders) < 2:
        raise ValueError(f"orders must be integers >= 2, got {orders}")
    tau0 = float(tau0)
    if not tau0 > 0:
        raise ValueError(f"tau0 must be > 0 (np.inf allowed), got {tau0}")
    return A, m_arr, d_arr, src, orders, tau0


def correlate(src, n, rates, source_cumulants, orders, correlation):
    """The problem's ``(sources, rates, source_cumulants)`` with the common factor of
    ``correlation`` as one more source (:func:`._correlation.correlated_problem`);
    unchanged for ``correlation = 0``."""
    rho = check_correlation(correlation)
    if rho == 0.0:
        return src, rates, source_cumulants
    return correlated_problem(src, n, rates, source_cumulants, orders, rho)


def n_sources(src) -> int:
    """Number of sources of node indices (S,) or injection patterns (N, S)."""
    return src.shape[1] if src.ndim == 2 else src.size


def quasi_static_cumulants(source_cumulants, rates, orders, n_src):
    """Per-source ``kappa_p(delta P)`` for ``tau0 = inf`` (where ``c_p -> 0``)."""
    kap = _per_source(source_cumulants, "source_cumulants", orders, n_src, required=True)
    if rates is not None:
        raise ValueError("tau0 = inf: pass source_cumulants, not rates (c_p -> 0)")
    return kap


def standardize(cumulants: Mapping[int, np.ndarray]):
    """Variance, skewness and excess kurtosis from cumulants.

    Parameters
    ----------
    cumulants : mapping
        ``{2: kappa_2, 3: kappa_3, 4: kappa_4}`` (arrays, rad^p).

    Returns
    -------
    variance, skewness, kurtosis : ndarray
        ``kappa_2`` (rad^2), ``kappa_3 / kappa_2^{3/2}``, ``kappa_4 / kappa_2^2``.
    """
    k2 = np.asarray(cumulants[2], dtype=float)
    return k2, np.asarray(cumulants[3]) / k2**1.5, np.asarray(cumulants[4]) / k2**2


def damped_green_function(L, d, sources, *, solve=None) -> np.ndarray:
    """Quasi-static response ``G~_1(s, i) = [L^+ (e_s - d / sum_j d_j)]_i``.

    A constant feed-in ``P`` at s makes the whole grid drift at ``omega = P / sum d``
    while each node absorbs ``d_i omega``; the angles relative to the mean settle at
    ``L^+ (e_s - d/sum d) P``. For uniform d this is ``L^+ e_s``, the ``G_1`` of paper
    ``eq:varlong`` and ``eq_moments``.

    Parameters
    ----------
    L : ndarray or sparse, shape (N, N)
        Laplacian, pu.
    d : float or array_like (N,)
        Damping, pu s.
    sources : array_like of int, or ndarray (N, S) of float
        Source nodes, or injection patterns (one column per source, as for
        :func:`stationary_cumulants`).
    solve : callable, optional
        ``rhs (N, K) -> L^+ rhs`` from an existing factorisation (e.g.
        :meth:`gridnoise.network.LaplacianSolver.apply`), to reuse it across calls;
        default a fresh sparse LU of the grounded `L`.

    Returns
    -------
    ndarray, shape (n_sources, N)
        pu^-1.
    """
    A = as_laplacian(L)
    n = A.shape[0]
    src = _as_sources(sources, n)
    d_arr = np.broadcast_to(np.asarray(d, dtype=float), (n,))
    if src.ndim == 2:  # patterns: the drift takes the whole injection sum_j V_js
        rhs = src - (d_arr / d_arr.sum())[:, None] * src.sum(axis=0)[None, :]
    else:
        rhs = np.zeros((n, src.size))
        rhs[src, np.arange(src.size)] = 1.0
        rhs -= (d_arr / d_arr.sum())[:, None]
    if solve is not None:
        return np.asarray(solve(rhs)).T
    csc = sp.csc_matrix(A)
    lu = spla.splu(csc[:-1, :-1].tocsc())  # grounded at the last node; rhs sums to zero
    x = np.zeros((n, rhs.shape[1]))
    x[:-1] = lu.solve(rhs[:-1])
    x -= x.mean(axis=0)
    return x.T


def quadrature_panels_bound(
    L, m: float, d: float, tol: float = DEFAULT_TOL, p_max: int = 4
) -> float:
    """Upper bound on the Gauss-Legendre panels of :func:`stationary_cumulants` (uniform m, d).

    With uniform ``m > 0`` and ``d`` every underdamped mode decays at ``gamma = d / 2m``
    and oscillates at ``omega_k = sqrt(lambda_k / m - gamma^2) <= sqrt(lambda_max / m)``,
    ``lambda_max <= 2 max_i L_ii`` (Gershgorin); it lives until at most
    ``ln(1/tol) / gamma`` and the panels advance its phase, times ``p_max``, by
    :data:`~gridnoise.theory._quadrature.MAX_PHASE`. So the panels number at most
    ``p_max omega_max ln(1/tol) / (gamma MAX_PHASE)`` (about 1.7 times the count for
    case118). Cheap: no eigendecomposition.

    Parameters
    ----------
    L : ndarray or sparse (N, N)
        Laplacian, pu.
    m, d : float
        Uniform inertia (pu s^2) and damping (pu s).
    tol : float
        Relative accuracy of the quadrature.
    p_max : int
        Highest cumulant order.

    Returns
    -------
    float
        The bound; 0 if nothing oscillates (``m = 0`` or every mode overdamped).
    """
    A = as_laplacian(L)
    lam_max = 2.0 * float(np.max(A.diagonal()))
    gamma = 0.5 * d / m if m > 0 else math.inf
    if not m > 0 or lam_max / m <= gamma**2:
        return 0.0
    omega = math.sqrt(lam_max / m - gamma**2)
    return p_max * omega * math.log(1.0 / tol) / (gamma * MAX_PHASE)


# ------------------------------------------------------------------------------ inputs


def _node_parameters(m, d, n):
    m_arr = np.broadcast_to(np.asarray(m, dtype=float), (n,)).copy()
    d_arr = np.broadcast_to(np.asarray(d, dtype=float), (n,)).copy()
    if not (np.all(np.isfinite(m_arr)) and np.all(m_arr >= 0)):
        raise ValueError("m must be finite and >= 0 (m_i = 0 marks first-order nodes)")
    if not (np.all(np.isfinite(d_arr)) and np.all(d_arr > 0)):
        raise ValueError("d must be finite and > 0")
    return m_arr, d_arr


def _as_sources(sources, n):
    src = np.atleast_1d(np.asarray(sources))
    if src.ndim == 2 and src.dtype.kind == "f":  # injection patterns (N, S)
        if src.shape[0] != n or src.shape[1] == 0 or not np.all(np.isfinite(src)):
            raise ValueError(
                f"injection patterns must be a finite ({n}, S) array, S >= 1, got shape {src.shape}"
            )
        return src
    if (
        src.size == 0
        or src.dtype.kind not in "iu"
        or src.ndim != 1
        or np.any((src < 0) | (src >= n))
    ):
        raise ValueError(f"sources must be node indices in 0..{n - 1}, got {sources!r}")
    return src.astype(np.intp)


def _per_source(mapping, name, orders, n_src, required):
    if mapping is None:
        if required:
            raise ValueError(f"{name} is required here")
        return None
    missing = [p for p in orders if p not in mapping]
    if missing:
        raise ValueError(f"{name} lacks orders {missing} (has {sorted(mapping)})")
    return {p: np.broadcast_to(np.asarray(mapping[p], dtype=float), (n_src,)) for p in orders}


def _rates(rates, source_cumulants, orders, n_src, tau0):
    if (rates is None) == (source_cumulants is None):
        raise ValueError("give exactly one of rates (c_p) and source_cumulants (kappa_p(delta P))")
    if rates is not None:
        return _per_source(rates, "rates", orders, n_src, True)
    kap = _per_source(source_cumulants, "source_cumulants", orders, n_src, True)
    return {p: p * kap[p] / tau0 for p in orders}


def _uniform(x) -> bool:
    return bool(np.ptp(x) <= _UNIFORM_RTOL * np.max(np.abs(x)))


def _family(A, m, d, src, tau0, modes, system):
    """Pick the cheapest exact route for (m, d) and build its response family."""
    all_first = not np.any(m > 0)
    ratio_uniform = bool(np.all(m > 0)) and _uniform(m / d)
    if system is None and (all_first or ratio_uniform):
        modes, scale = _weighted_modes(A, d, modes)
        if all_first:
            return first_order_modes(modes, scale, tau0, src)
        return second_order_modes(modes, scale, float(np.mean(m / d)), tau0, src)
    if system is None:
        system = cached("state_space", state_space_modes, A, m, d)
    return state_space_family(system, tau0, src)


def _weighted_modes(A, d, modes):
    """Modes with weights ``w`` proportional to ``d``, and the factor ``d / w``."""
    if modes is None:
        modes = cached("modes", laplacian_modes, A, None if _uniform(d) else d)
    modes.check_nodes(d.size)
    ratio = d / modes.weights
    if not _uniform(ratio):
        raise ValueError("modes were computed with weights not proportional to d")
    return modes, float(np.mean(ratio))


# ------------------------------------------------------------------------------ quadrature


def _amplitudes(family, direct=None):
    """Node-relative amplitude bound ``a_k`` of each mode's modal part, and ``g0``.

    ``direct`` (N, S), optional: a further ``exp(-t/tau0)`` term of the response (the
    instantaneous part of a frequency response, :mod:`._functionals`).
    """
    Y, X = family.Y, family.X
    weight = np.abs(X).max(axis=1) * family.bound  # (K,)
    g0 = (Y @ (family.r0_residue[:, None] * X)).real  # (N, S): OU part of h
    if direct is not None:
        g0 = g0 + direct
    scale = np.abs(g0).max(axis=1)
    return mode_amplitudes(np.ascontiguousarray(Y), weight, scale), g0


def _rule(family, amp, orders, tol, start=1.0 / 3.0):
    """Quadrature nodes/weights in t, the death time of every (split) mode, and the sampling.

    The log-trapezoid starts at ``tol**start / fastest``: ``start = 1/3`` for responses
    vanishing at ``t = 0`` (angles: ``h^p ~ t^p``), ``1`` for responses that do not
    (frequencies: the part below the first node is then ``<= tol`` relative). The last
    return value lists the :class:`~._quadrature.SampleBlock` of the nodes.
    """
    p_max = max(orders)
    live = amp >= tol
    death = np.where(live, np.log(np.maximum(amp, tol) / tol) / family.decay, 0.0)
    death = np.where(family.special, np.inf, death)
    finite = death[np.isfinite(death)]
    t_end = max(finite.max() if finite.size else 0.0, math.log(1.0 / tol) / (2.0 * family.r0))
    if np.any(family.special):
        sp_ = family.special & live
        if np.any(sp_):
            t_end = max(t_end, float(np.max(np.log(amp[sp_] / tol) / family.decay[sp_])))
    fastest = p_max * max(float(np.max(family.fastest[live], initial=0.0)), family.r0)
    osc = family.frequency[live] / family.decay[live]
    coarse = None
    if osc.size == 0 or osc.max() <= _MAX_OSCILLATION:
        t_min = tol**start / fastest
        step = trapezoid_step(tol * _TRAPEZOID_SAFETY, _RESPONSE_STRIP)
        nodes, weights, coarse = log_trapezoid(t_min, t_end, step)
        return nodes, weights, coarse, death, _direct_blocks(nodes.size)
    running = _alive_maximum(death, p_max * family.frequency)
    try:
        breaks = oscillatory_breaks(t_end, fastest, running)
    except QuadratureCostError as exc:
        oscillating = live & (family.frequency > 0)
        slowest = float(np.min(family.decay[oscillating]))
        quality = float(np.max(family.frequency[oscillating] / family.decay[oscillating]))
        raise QuadratureCostError(
            f"exact theory: {exc}; the slowest oscillating mode decays at {slowest:.3g} "
            f"1/s (quality factor up to {quality:.3g}): the damping is too small for "
            "the exact quadrature (raise d, or d/m)"
        ) from None
    nodes, weights = gauss_legendre_panels(breaks, GL_NODES)
    eps = tol * _INTERPOLATION_SAFETY
    if eps < _INTERPOLATION_FLOOR:
        return nodes, weights, coarse, death, _direct_blocks(nodes.size)
    rate = _sampling_rate(family, death, eps)
    return nodes, weights, coarse, death, sampling_blocks(breaks, nodes, GL_NODES, rate, eps)


def _alive_maximum(death, values):
    """``t -> max values[k]`` over the modes still alive at t (``death[k] > t``), 0 if none."""
    order = np.argsort(-death)
    sorted_death = death[order]
    running = np.maximum.accumulate(values[order])

    def maximum(t):
        alive = int(np.searchsorted(-sorted_death, -t, side="left"))
        return float(running[alive - 1]) if alive else 0.0

    return maximum


def _sampling_rate(family, death, eps):
    """``t -> `` bound on ``|z|`` (1/s) of every ``exp(z t)`` in the response alive at t.

    A split mode contributes while alive (its poles' moduli), a special one always (its
    poles and the OU pole), and the OU part ``exp(-t/tau0) g0`` until it is below ``eps``
    of the node scale even after interpolation (``|g0| <=`` scale, interpolants of
    :data:`~._quadrature.MAX_SAMPLES` points within 5 times the function's maximum).
    """
    poles = np.hypot(family.fastest, family.frequency)
    modes = _alive_maximum(np.where(family.special, 0.0, death), poles)
    special = float(np.max(poles[family.special], initial=0.0))
    if np.any(family.special):
        special = max(special, family.r0)
    t_ou = math.log(5.0 / eps) / family.r0

    def rate(t):
        return max(modes(t), special, family.r0 if t < t_ou else 0.0)

    return rate


def _direct_blocks(n_nodes, chunk=64):
    """Blocks that evaluate the response at the nodes themselves."""
    return [SampleBlock(j, min(j + chunk, n_nodes), None) for j in range(0, n_nodes, chunk)]


def _integrate_powers(family, orders, tol, *, direct=None, start=1.0 / 3.0):
    """``{p: (S, N) int_0^inf h_{s,i}(t)^p dt}`` (``direct``, ``start``: :func:`_amplitudes`,
    :func:`_rule`), each source on its own rule on grids of :data:`_PER_SOURCE_NODES`
    nodes or more.

    A rule shared by all sources must follow the union of their responses: every mode
    lives as long as its longest-lived source keeps it above ``tol`` and the sampling
    follows the fastest of those. On GB (N = 2,155, homogeneous, tau0 = 0.2 s, tol 1e-6)
    the 120 sources of Fig. 3 together need 4,727 sampled times, one at a time 1,691 on
    average (294 to 4,096), so the GEMMs (the cost: ``2 N K`` flops per time and source)
    do 2.8 times less work per source; each source's GEMM, ``(times, K) @ (K, N)``, is
    still BLAS-3. Per source the accuracy is that of a one-source call (``tol`` relative
    to that source's own response), never less than on the shared rule. Small grids keep
    the shared rule: there a GEMM per source and block costs more in calls than in flops.
    """
    n_src = family.X.shape[1]
    if n_src == 1 or family.Y.shape[0] < _PER_SOURCE_NODES:
        return _integrate_group(family, orders, tol, direct=direct, start=start)
    acc = {p: np.empty((n_src, family.Y.shape[0])) for p in orders}
    for s in range(n_src):
        one = dataclasses.replace(family, X=family.X[:, s : s + 1])
        part = _integrate_group(
            one, orders, tol, direct=None if direct is None else direct[:, s : s + 1], start=start
        )
        for p in orders:
            acc[p][s] = part[p][0]
    return acc


def _integrate_group(family, orders, tol, *, direct=None, start=1.0 / 3.0):
    """:func:`_integrate_powers` of all of ``family``'s sources on one shared rule.

    ``h(t) = exp(-t/tau0) g0 + sum_{live k} Re[phi_k(t) X_ks] Y_ik + specials``: the split
    modes are grouped into octave bands of their poles' moduli (:func:`_mode_bands`) and
    sorted by death time within a band, so the live ones at time t are a prefix of each
    band, and each band's product is one GEMM per run of blocks of times
    (:func:`_gemm_chunks`) with the sources stacked along its rows. On oscillatory rules
    the response is sampled at Chebyshev points of blocks of panels and interpolated to
    the panels' nodes (:func:`~._quadrature.sampling_blocks`), so the GEMM's rows follow
    the bandwidth of ``h``, not the ``p`` times larger one of ``h^p``; a band whose modes
    are slower than the block's fastest is sampled at fewer Chebyshev points of the same
    interval (as many as its own fastest pole needs, by the same interpolation bound)
    and resampled to the block's points, which carries its polynomial exactly.
    """
    amp, g0 = _amplitudes(family, direct)
    nodes, weights, coarse, death, blocks = _rule(family, amp, orders, tol, start)
    banded = any(b.span is not None for b in blocks)
    bands = _mode_bands(family, death, _BANDS if banded else 1)
    cols = np.concatenate([band.cols for band in bands]) if bands else np.zeros(0, np.intp)
    special = np.flatnonzero(family.special)
    out_split = _real_pair(np.take(family.Y, cols, axis=1))  # (N, K) or (N, 2K), contiguous
    out_special = _real_pair(np.take(family.Y, special, axis=1))
    X_split, X_special = family.X[cols], family.X[special]
    n, n_src = family.Y.shape[0], family.X.shape[1]
    acc = {p: np.zeros((n_src, n)) for p in orders}
    est = {p: np.zeros((n_src, n)) for p in orders} if coarse is not None else None
    width = max(n, family.Y.shape[1], 1)
    g0_rows = np.ascontiguousarray(g0.T)  # (S, N)
    eps = tol * _INTERPOLATION_SAFETY
    logger.debug(
        "exact cumulants: %s, %d nodes, %d samples, t in [%.3g, %.3g] s, %d modes (%d special)",
        type(family).__name__,
        nodes.size,
        sum(b.hi - b.lo if b.times is None else b.times.size for b in blocks),
        nodes[0],
        nodes[-1],
        family.Y.shape[1],
        special.size,
    )
    for chunk in _gemm_chunks(blocks, nodes, n_src, width):
        times = [nodes[b.lo : b.hi] if b.times is None else b.times for b in chunk]
        t = np.concatenate(times)
        offsets = np.cumsum([0] + [tb.size for tb in times])
        phi_special = family.full(t, special) if special.size else None
        ou = np.exp(-family.r0 * t)
        rows = max(1, _BLOCK_ELEMENTS // (width * t.size))
        for s0 in range(0, n_src, rows):
            sl = slice(s0, min(s0 + rows, n_src))
            # h[j, s, i], sources stacked along the rows of one product
            h = np.empty((t.size, sl.stop - sl.start, n))
            np.multiply(ou[:, None, None], g0_rows[None, sl, :], out=h)
            if special.size:
                h += _combine(phi_special, X_special[:, sl], out_special, special.size).reshape(
                    h.shape
                )
            later = []
            for band in bands:
                later += _add_band(
                    h, family, band, chunk, times, offsets, X_split[:, sl], out_split, eps
                )
            _add_resampled(h, offsets, later)
            for j, block in enumerate(chunk):
                part = h[offsets[j] : offsets[j + 1]]
                _accumulate(acc, est, part.reshape(part.shape[0], -1), block, weights, coarse, sl)
    if est is not None:
        for p in orders:
            scale = np.max(np.abs(acc[p]))
            rel = float(np.max(np.abs(acc[p] - est[p])) / scale) if scale else 0.0
            logger.debug("kappa_%d: step-2h estimate %.2e (relative to max)", p, rel)
    return acc


@dataclasses.dataclass(frozen=True, eq=False)
class _Band:
    """Split modes ``cols`` of one band, by death time (descending); they are the columns
    ``lo:lo + cols.size`` of the band-ordered output weights; ``pole`` is the running
    maximum of their poles' moduli (1/s)."""

    lo: int
    cols: np.ndarray
    death: np.ndarray
    pole: np.ndarray


def _mode_bands(family, death, n_bands):
    """The split modes in ``n_bands`` octave bands of ``|pole|`` (fastest first; the last
    band takes all slower ones), each sorted by death time, longest-lived first."""
    split = np.flatnonzero(~family.special)
    poles = np.hypot(family.fastest, family.frequency)[split]
    top = float(poles.max(initial=0.0))
    band = np.zeros(split.size, dtype=np.intp)
    if top > 0.0 and n_bands > 1:
        ratio = top / np.maximum(poles, top * 2.0 ** (-n_bands))
        band = np.minimum(np.floor(np.log2(ratio)).astype(np.intp), n_bands - 1)
    out, lo = [], 0
    for b in range(n_bands):
        members = np.flatnonzero(band == b)
        if members.size == 0:
            continue
        members = members[np.argsort(-death[split[members]], kind="stable")]
        cols = split[members]
        out.append(_Band(lo, cols, death[cols], np.maximum.accumulate(poles[members])))
        lo += cols.size
    return out


def _add_band(h, family, band, chunk, times, offsets, X, out, eps):
    """Add one band's modal part to ``h`` (t, S', N) on the blocks of ``chunk``.

    Each block evaluates the band's modes live at its first time, at its own times or,
    where the band's fastest live pole needs fewer Chebyshev points of the block's
    interval (:func:`~._quadrature.points_for_reach`) and that saves more GEMM flops
    than the resampling to its own points costs (:data:`_RESAMPLE_COST`), at those.
    Returns the resampled parts, ``[(block index, matrix, values)]``, for the caller
    to add in one product per block (:func:`_add_resampled`).
    """
    live = [int(np.count_nonzero(band.death > tb[0])) for tb in times]  # non-increasing
    k = live[0]
    if k == 0:
        return []
    points, resample = [], []
    for block, tb, kb in zip(chunk, times, live, strict=True):
        m = 0
        if kb and block.span is not None:
            a, b = block.span
            m = points_for_reach(0.5 * (b - a) * float(band.pole[kb - 1]), eps)
        if 0 < m < tb.size and (tb.size - m) * kb > _RESAMPLE_COST * tb.size * m:
            points.append(chebyshev_points(m, *block.span))
            resample.append(chebyshev_resampling(m, tb.size))
        else:
            points.append(tb if kb else tb[:0])
            resample.append(None)
    t = np.concatenate(points)
    phi = family.modal_part(t, band.cols[:k])
    first = np.cumsum([0] + [p.size for p in points])
    for j, kb in enumerate(live):  # each block keeps exactly its own live modes
        if kb < k:
            phi[first[j] : first[j + 1], kb:] = 0.0
    cols = tuple(o[:, band.lo : band.lo + k] for o in out)
    n_s = X.shape[1]
    g = _combine(phi, X[band.lo : band.lo + k], cols, k).reshape(t.size, n_s * h.shape[2])
    flat = h.reshape(h.shape[0], -1)
    later = []
    for j, mat in enumerate(resample):
        part = g[first[j] : first[j + 1]]
        if part.shape[0] == 0:
            continue
        if mat is None:
            flat[offsets[j] : offsets[j + 1]] += part
        else:
            later.append((j, mat, part))
    return later


def _add_resampled(h, offsets, parts):
    """Add the resampled band parts of :func:`_add_band` to ``h``, one product per block
    (the bands' matrices side by side, their values stacked)."""
    flat = h.reshape(h.shape[0], -1)
    by_block: dict[int, list] = {}
    for j, mat, part in parts:
        by_block.setdefault(j, []).append((mat, part))
    for j, pairs in by_block.items():
        mat = np.hstack([m for m, _ in pairs]) if len(pairs) > 1 else pairs[0][0]
        values = np.vstack([v for _, v in pairs]) if len(pairs) > 1 else pairs[0][1]
        flat[offsets[j] : offsets[j + 1]] += mat @ values


def _gemm_chunks(blocks, nodes, n_src, width):
    """Consecutive sample blocks grouped into one product of at least :data:`_GEMM_ROWS`
    rows (times x sources) where that fits :data:`_BLOCK_ELEMENTS` of ``width`` columns."""
    chunk: list[SampleBlock] = []
    times = 0
    for block in blocks:
        size = block.hi - block.lo if block.times is None else block.times.size
        if chunk and (times * n_src >= _GEMM_ROWS or (times + size) * width > _BLOCK_ELEMENTS):
            yield chunk
            chunk, times = [], 0
        chunk.append(block)
        times += size
    if chunk:
        yield chunk


def _accumulate(acc, est, values, block, weights, coarse, sources):
    """Add ``sum_j w_j h_j^p`` over one block's nodes to ``acc[p][sources]`` (and ``est``).

    ``values`` (n_times, S' * N) are the response at ``block``'s times; interpolated to
    the nodes in column slices that stay in cache, whose powers are summed by one
    compiled pass (:func:`._kernels.power_sums`).
    """
    w = weights[block.lo : block.hi]
    rule = w[None, :] if est is None else np.stack([w, coarse[block.lo : block.hi]])
    p_max = max(acc)
    rows = block.hi - block.lo
    cols = values.shape[1]
    step = max(64, _CACHE_ELEMENTS // rows)
    targets = {p: acc[p][sources].reshape(-1) for p in acc}  # views: sources is a slice
    coarse_targets = None if est is None else {p: est[p][sources].reshape(-1) for p in est}
    for c0 in range(0, cols, step):
        cs = slice(c0, min(c0 + step, cols))
        h = values[:, cs] if block.interp is None else block.interp @ values[:, cs]
        sums = np.zeros((p_max - 1, rule.shape[0], h.shape[1]))
        power_sums(np.ascontiguousarray(h), rule, sums)
        for p in acc:
            targets[p][cs] += sums[p - 2, 0]
            if coarse_targets is not None:
                coarse_targets[p][cs] += sums[p - 2, 1]


def _real_pair(Y):
    """Output weights for real GEMMs: ``(Y,)``, or ``(Re Y, -Im Y)`` if complex (contiguous)."""
    if np.iscomplexobj(Y):
        return np.ascontiguousarray(Y.real), np.ascontiguousarray(-Y.imag)
    return (np.ascontiguousarray(Y),)


def _combine(phi, X, out, k):
    """``sum_k Re[phi[j, k] X[k, s] Y[i, k]]`` as (n_t * S, N) rows.

    ``out`` is :func:`_real_pair` of ``Y``; its first ``k`` columns are used (views, so
    no copy: BLAS takes the leading dimension).
    """
    a = (phi[:, None, :] * X.T[None, :, :]).reshape(-1, k)  # (n_t * S, k)
    if len(out) == 2:
        return a.real @ out[0][:, :k].T + a.imag @ out[1][:, :k].T
    return a.real @ out[0][:, :k].T  # real Y: Re(a Y) = Re(a) Y
