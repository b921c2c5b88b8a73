"""Quadrature rules for ``int_0^inf F(t) dt`` with ``F`` a power of a sum of exponentials.

Two rules:

* :func:`log_trapezoid` — the trapezoidal rule in ``x = ln t`` for integrands that are
  analytic and decaying in the sector ``|arg t| < pi/2`` (sums of *real* decaying
  exponentials: heat kernels, overdamped responses). The error is geometric in
  ``1/h`` (:func:`trapezoid_step`); the even-indexed sub-rule (step ``2h``) is returned
  too, so every integral comes with a free error estimate.
* :func:`gauss_legendre_panels` on breakpoints from :func:`oscillatory_breaks` —
  composite Gauss-Legendre for responses containing underdamped oscillations, which
  are not analytic in any useful sector; panels grow geometrically where nothing
  oscillates and are capped to a fixed phase advance where something does.

The integrand ``h^p`` oscillates ``p`` times faster than the response ``h`` itself, so
:func:`sampling_blocks` groups consecutive panels into blocks on which ``h`` is sampled
at a few Chebyshev points only and carried to the panels' nodes by polynomial
interpolation (:func:`interpolation_matrix`, :func:`interpolation_reach`): the expensive
evaluations of ``h`` then follow the bandwidth of ``h``, not that of ``h^p``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable

import numpy as np
import scipy.special

__all__ = [
    "GL_NODES",
    "MAX_PANELS",
    "MAX_PHASE",
    "QuadratureCostError",
    "SampleBlock",
    "gauss_legendre_panels",
    "interpolation_matrix",
    "interpolation_reach",
    "log_trapezoid",
    "chebyshev_resampling",
    "oscillatory_breaks",
    "points_for_reach",
    "sampling_blocks",
    "trapezoid_step",
]

#: Half-width ``a`` of the analyticity strip used to choose the trapezoid step.
STRIP_HALF_WIDTH = 1.5
#: Gauss-Legendre nodes per panel.
GL_NODES = 20
#: Largest ``Omega * width`` on a panel (rad): 20-point Gauss-Legendre integrates
#: ``cos(Omega t)`` to ~5e-15 relative there (measured).
MAX_PHASE = 28.0
#: Largest ``rate * width`` on a panel: 20-point GL integrates ``exp(-rate t)`` to ~4e-14.
MAX_DECAY = 40.0
#: Geometric growth of the panels where nothing oscillates.
PANEL_GROWTH = 3.0
#: Most panels of one oscillatory rule (4e6 nodes, 64 MB of nodes and weights). The count
#: grows as the quality factor omega/decay of the slowest-decaying oscillation (1/d for
#: homogeneous damping): about 130 for case118 at m = 1, d = 0.5; 200,000 at d ~ 5e-4.
MAX_PANELS = 200_000


class QuadratureCostError(ValueError):
    """A rule would need more than :data:`MAX_PANELS` panels (an oscillation too weakly damped)."""


def trapezoid_step(tol: float, strip: float = STRIP_HALF_WIDTH) -> float:
    """Step ``h`` in ``ln t`` with ``2 / (cos(a) (exp(2 pi a / h) - 1)) <= tol``.

    This is the trapezoidal-rule bound ``|I - T_h| <= 2 M(a) / (exp(2 pi a/h) - 1)``
    (Trefethen & Weideman, SIAM Rev. 56, 385 (2014), Thm 5.1) with ``M(a)`` the
    ``L1`` norm of the integrand on the lines ``Im x = +-a``, here bounded by
    ``M(0) / cos(a)`` (see :func:`gridnoise.theory.green_function`).

    Parameters
    ----------
    tol : float
        Target relative error, ``0 < tol < 1``.
    strip : float
        Half-width ``a < pi/2`` of the strip.

    Returns
    -------
    float
        The step ``h``.
    """
    if not 0.0 < tol < 1.0:
        raise ValueError(f"tol must be in (0, 1), got {tol}")
    return 2.0 * math.pi * strip / math.log1p(2.0 / (tol * math.cos(strip)))


def log_trapezoid(t_min: float, t_max: float, step: float):
    """Trapezoidal rule in ``x = ln t`` on the grid ``x_k = k h`` covering ``[t_min, t_max]``.

    Parameters
    ----------
    t_min, t_max : float
        Truncation points, ``0 < t_min < t_max``.
    step : float
        ``h``.

    Returns
    -------
    nodes : ndarray (n,)
        ``t_k = exp(k h)``, ascending.
    weights : ndarray (n,)
        ``h t_k`` (``dt = t dx``).
    coarse : ndarray (n,)
        Weights of the step-``2h`` sub-rule on the even ``k`` (zero on the odd ones).
    """
    if not 0.0 < t_min < t_max:
        raise ValueError(f"need 0 < t_min < t_max, got {t_min}, {t_max}")
    k_lo = math.floor(math.log(t_min) / step)
    k_hi = math.ceil(math.log(t_max) / step)
    k = np.arange(k_lo, k_hi + 1)
    nodes = np.exp(k * step)
    weights = step * nodes
    coarse = np.where(k % 2 == 0, 2.0 * weights, 0.0)
    return nodes, weights, coarse


def gauss_legendre_panels(breaks: np.ndarray, n: int = GL_NODES):
    """Composite ``n``-point Gauss-Legendre rule on the panels ``[breaks[j], breaks[j+1]]``.

    Returns
    -------
    nodes, weights : ndarray (n * (len(breaks) - 1),)
    """
    x, w = np.polynomial.legendre.leggauss(n)
    lo, hi = np.asarray(breaks[:-1]), np.asarray(breaks[1:])
    half = 0.5 * (hi - lo)
    nodes = (lo + half)[:, None] + half[:, None] * x[None, :]
    weights = half[:, None] * w[None, :]
    return nodes.ravel(), weights.ravel()


def oscillatory_breaks(
    t_end: float,
    fastest_rate: float,
    frequency: Callable[[float], float],
) -> np.ndarray:
    """Panel breakpoints for a response with decay rates up to ``fastest_rate``.

    The first panel is ``[0, MAX_DECAY / fastest_rate]``; panels then grow by
    :data:`PANEL_GROWTH`, but never advance the phase of the fastest oscillation
    still alive (``frequency(t)``, rad/s, non-increasing) by more than
    :data:`MAX_PHASE`.

    Parameters
    ----------
    t_end : float
        End of the integration range, s.
    fastest_rate : float
        Largest decay rate (or rate sum) in the integrand, 1/s.
    frequency : callable
        ``t -> Omega(t)``: the largest angular frequency of the integrand at time t.

    Returns
    -------
    ndarray
        Ascending breakpoints from 0 to >= ``t_end``.

    Raises
    ------
    QuadratureCostError
        If more than :data:`MAX_PANELS` panels would be needed (found after at most
        that many steps, so the cost of finding out is bounded too).
    """
    t = min(MAX_DECAY / fastest_rate, t_end)
    omega0 = frequency(0.0)
    if omega0 > 0.0:
        t = min(t, MAX_PHASE / omega0)
    breaks = [0.0, t]
    while t < t_end:
        width = (PANEL_GROWTH - 1.0) * t
        omega = frequency(t)
        if omega > 0.0:
            width = min(width, MAX_PHASE / omega)
        t = t + width
        breaks.append(t)
        if len(breaks) > MAX_PANELS:
            left = (t_end - t) * omega / MAX_PHASE  # panels still to come, at most
            raise QuadratureCostError(
                f"the response still oscillates at {omega:.3g} rad/s after {t:.3g} s and lives "
                f"until {t_end:.3g} s: about {len(breaks) + left:.2g} quadrature panels, "
                f"more than the {MAX_PANELS} allowed"
            )
    return np.asarray(breaks)


# ------------------------------------------------------------------------ interpolated sampling

#: Most Chebyshev sample points of one block (the reach grows ~ n/2 rad per half-width).
MAX_SAMPLES = 64


@dataclasses.dataclass(frozen=True, eq=False)
class SampleBlock:
    """Where a run of quadrature nodes ``nodes[lo:hi]`` gets its integrand values from.

    Attributes
    ----------
    lo, hi : int
        The nodes' index range.
    times : ndarray (n,) or None
        Chebyshev points of the block (s) at which the response is evaluated; None: at
        the nodes themselves.
    interp : ndarray (hi - lo, n) or None
        Interpolation matrix from the values at ``times`` to the values at the nodes.
    span : tuple of float or None
        The interval ``(a, b)`` (s) whose Chebyshev points ``times`` are; None with
        ``times``.
    """

    lo: int
    hi: int
    times: np.ndarray | None = None
    interp: np.ndarray | None = None
    span: tuple[float, float] | None = None


def chebyshev_points(n: int, a: float, b: float) -> np.ndarray:
    """The ``n`` Chebyshev points of the first kind on ``[a, b]``, ascending."""
    k = np.arange(n)
    x = -np.cos((2 * k + 1) * np.pi / (2 * n))
    return a + 0.5 * (b - a) * (x + 1.0)


def interpolation_matrix(n: int, a: float, b: float, targets: np.ndarray) -> np.ndarray:
    """Matrix of the degree ``n - 1`` interpolant at :func:`chebyshev_points` ``(n, a, b)``.

    Barycentric formula with the closed-form weights of the first-kind points
    (Berrut & Trefethen, SIAM Rev. 46, 501 (2004), eq. 5.3): ``values(targets) ~ M @
    values(points)``; a target on a point gets that point's value.

    Returns
    -------
    ndarray (len(targets), n)
    """
    k = np.arange(n)
    x = -np.cos((2 * k + 1) * np.pi / (2 * n))
    w = (-1.0) ** k * np.sin((2 * k + 1) * np.pi / (2 * n))
    u = (2.0 * np.asarray(targets, dtype=float) - (a + b)) / (b - a)
    diff = u[:, None] - x[None, :]
    hit = diff == 0.0
    diff[hit] = 1.0
    m = w[None, :] / diff
    m /= m.sum(axis=1, keepdims=True)
    rows = np.flatnonzero(hit.any(axis=1))
    m[rows] = hit[rows].astype(float)
    return m


@functools.lru_cache(maxsize=64)
def interpolation_reach(n: int, eps: float) -> float:
    """Largest ``a = |z| (b - a) / 2`` for which ``n`` Chebyshev points carry ``exp(z t)``.

    ``exp(i a x)`` on ``[-1, 1]`` has the Chebyshev coefficients ``2 i^k J_k(a)``; the
    interpolant's error is at most twice the coefficients' tail (Trefethen, *Approximation
    Theory and Approximation Practice*, Thm 4.2), so ``4 sum_{k>=n} |J_k(a)| <= eps``
    bounds it relative to ``max |exp(z t)|`` on the interval. The oscillating ``z`` is the
    worst of all ``z`` of a given modulus (measured: decay only helps).

    Parameters
    ----------
    n : int
        Number of points.
    eps : float
        Relative accuracy.

    Returns
    -------
    float
        The reach ``a`` (rad), 0 if none.
    """
    k = np.arange(n, n + 80)

    def error(a: float) -> float:
        return 4.0 * float(np.sum(np.abs(scipy.special.jv(k, a))))

    lo, hi = 0.0, float(n)
    if error(1e-3) > eps:
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if error(mid) <= eps else (lo, mid)
    return lo


def sampling_blocks(
    breaks: np.ndarray,
    nodes: np.ndarray,
    per_panel: int,
    rate: Callable[[float], float],
    eps: float,
) -> list[SampleBlock]:
    """Group the panels ``[breaks[j], breaks[j+1]]`` into blocks sampled at Chebyshev points.

    A block starting at ``t`` spans the panels that fit in ``2 reach / rate(t)``
    (:func:`interpolation_reach` of :data:`MAX_SAMPLES` points), ``rate(t)`` (1/s) bounding
    ``|z|`` of every exponential ``exp(z t)`` still in the integrand at ``t``. It is
    sampled at the fewest Chebyshev points that reach across it, or at its own nodes
    where those are not more.

    Parameters
    ----------
    breaks : ndarray
        Panel breakpoints (:func:`oscillatory_breaks`).
    nodes : ndarray
        The panels' quadrature nodes, ``per_panel`` per panel, in order.
    per_panel : int
        Nodes per panel.
    rate : callable
        ``t -> max |z|`` (1/s), non-increasing.
    eps : float
        Relative accuracy of the interpolation.

    Returns
    -------
    list of SampleBlock
        Covering ``nodes`` in order.
    """
    reach = interpolation_reach(MAX_SAMPLES, eps)
    blocks = []
    j, n_panels = 0, len(breaks) - 1
    while j < n_panels:
        start = breaks[j]
        z = rate(start)
        limit = math.inf if z <= 0.0 else 2.0 * reach / z
        stop = int(np.searchsorted(breaks, start + limit, side="right")) - 1
        stop = min(max(stop, j + 1), n_panels)
        lo, hi = j * per_panel, stop * per_panel
        half = 0.5 * (breaks[stop] - start) * z
        n = next((m for m in range(2, MAX_SAMPLES + 1) if interpolation_reach(m, eps) >= half), 0)
        if n == 0 or n >= hi - lo:
            blocks.append(SampleBlock(lo, hi))
        else:
            end = float(breaks[stop])
            times = chebyshev_points(n, float(start), end)
            interp = interpolation_matrix(n, float(start), end, nodes[lo:hi])
            blocks.append(SampleBlock(lo, hi, times, interp, (float(start), end)))
        j = stop
    return blocks


def points_for_reach(half: float, eps: float) -> int:
    """Fewest Chebyshev points (2 .. :data:`MAX_SAMPLES`) whose
    :func:`interpolation_reach` is ``>= half``; 0 if none."""
    reach = _reaches(eps)
    n = int(np.searchsorted(reach, half, side="left")) + 2
    return n if n <= MAX_SAMPLES else 0


@functools.lru_cache(maxsize=16)
def _reaches(eps: float) -> np.ndarray:
    """:func:`interpolation_reach` of 2 .. :data:`MAX_SAMPLES` points (non-decreasing)."""
    return np.maximum.accumulate([interpolation_reach(n, eps) for n in range(2, MAX_SAMPLES + 1)])


@functools.lru_cache(maxsize=4096)
def chebyshev_resampling(n_from: int, n_to: int) -> np.ndarray:
    """:func:`interpolation_matrix` from ``n_from`` to ``n_to`` Chebyshev points of one
    interval (the same for every interval: the map is affine-invariant), (n_to, n_from)."""
    m = interpolation_matrix(n_from, -1.0, 1.0, chebyshev_points(n_to, -1.0, 1.0))
    m.setflags(write=False)
    return m
