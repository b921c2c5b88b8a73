"""Divided differences of ``z -> exp(z t)``: impulse responses of chains of linear filters.

The response of an OU filter (rate ``1/tau0``) followed by a damped oscillator
``m c'' + d c' + lambda c`` (paper ``eq:langevin2``) to a unit impulse is the
inverse Laplace transform of ``1 / ((z + 1/tau0)(m z^2 + d z + lambda))``, i.e.
``(1/m) exp[r0, r1, r2](t)``, the second divided difference of ``exp(. t)`` at the
three poles. The textbook partial fractions cancel catastrophically when two poles
nearly coincide (resonance ``1/tau0 ~ lambda/d``, critical damping
``d^2 ~ 4 m lambda``); the functions here are accurate to a few ulps of
``max |exp(z t)|`` for every configuration: a Taylor series when all nodes are within
``1/t`` of their centre, ``expm1``-based two-point differences otherwise.

Nodes are complex (conjugate pairs allowed) with non-positive real parts; ``t >= 0``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dd2", "dd3", "e1"]

#: Below this modulus ``expm1(z)/z`` is summed as a Taylor series.
_E1_SERIES_RADIUS = 0.5
_E1_TERMS = 17
#: The three-point series is used when all scaled nodes lie within this radius.
_DD3_SERIES_RADIUS = 1.0
_DD3_TERMS = 22


def e1(z: np.ndarray) -> np.ndarray:
    """``(exp(z) - 1) / z`` for complex ``z`` (value 1 at ``z = 0``), stable everywhere.

    Parameters
    ----------
    z : ndarray of complex

    Returns
    -------
    ndarray of complex, same shape.
    """
    z = np.asarray(z, dtype=complex)
    out = np.empty_like(z)
    small = np.abs(z) < _E1_SERIES_RADIUS
    zs = z[small]
    acc = np.ones_like(zs)
    for k in range(_E1_TERMS, 0, -1):  # Horner for sum z^k / (k+1)!
        acc = 1.0 + acc * zs / (k + 1)
    out[small] = acc
    zb = z[~small]
    x, y = zb.real, zb.imag
    re = np.expm1(x) * np.cos(y) - 2.0 * np.sin(0.5 * y) ** 2
    im = np.exp(x) * np.sin(y)
    out[~small] = (re + 1j * im) / zb
    return out


def dd2(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """First divided difference ``(exp(a t) - exp(b t)) / (a - b)`` (limit ``t exp(a t)``).

    Parameters
    ----------
    a, b : ndarray of complex, broadcastable
        Nodes, 1/s, ``Re <= 0``.
    t : ndarray of float, broadcastable
        Times >= 0, s.

    Returns
    -------
    ndarray of complex, broadcast shape; units s.
    """
    a, b, t = np.broadcast_arrays(np.asarray(a, complex), np.asarray(b, complex), np.asarray(t))
    swap = b.real > a.real  # expand about the node with the larger real part: no overflow
    hi = np.where(swap, b, a)
    lo = np.where(swap, a, b)
    return t * np.exp(hi * t) * e1((lo - hi) * t)


def dd3(a: np.ndarray, b: np.ndarray, c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Second divided difference of ``z -> exp(z t)`` at ``a, b, c`` (any coincidences).

    Parameters
    ----------
    a, b, c : ndarray of complex, broadcastable
        Nodes, 1/s, ``Re <= 0``.
    t : ndarray of float, broadcastable
        Times >= 0, s.

    Returns
    -------
    ndarray of complex, broadcast shape; units s^2. For the poles of a real filter
    (real nodes or a conjugate pair) the result is real up to rounding.
    """
    a, b, c, t = np.broadcast_arrays(
        np.asarray(a, complex), np.asarray(b, complex), np.asarray(c, complex), np.asarray(t)
    )
    centre = (a + b + c) / 3.0
    spread = np.maximum(np.maximum(np.abs(a - centre), np.abs(b - centre)), np.abs(c - centre))
    series = spread * t <= _DD3_SERIES_RADIUS
    out = np.empty(a.shape, dtype=complex)
    if np.any(series):
        out[series] = _dd3_series(a[series], b[series], c[series], centre[series], t[series])
    far = ~series
    if np.any(far):
        out[far] = _dd3_direct(a[far], b[far], c[far], t[far])
    return out


def _dd3_series(a, b, c, centre, t):
    """``exp(centre t) t^2 sum_k h_k(a', b', c') / (k+2)!`` with scaled ``|a'|, |b'|, |c'| <= 1``.

    ``h_k`` are the complete homogeneous symmetric polynomials of the scaled nodes
    ``(node - centre) t``; the truncation error is below ``1 / (2 * 22!)``.
    """
    wa, wb, wc = (a - centre) * t, (b - centre) * t, (c - centre) * t
    h1 = np.ones_like(wa)
    h2 = np.ones_like(wa)
    h3 = np.ones_like(wa)
    total = 0.5 * h3
    for k in range(1, _DD3_TERMS):
        h1 = h1 * wa
        h2 = wb * h2 + h1
        h3 = wc * h3 + h2
        total = total + h3 / math.factorial(k + 2)
    return np.exp(centre * t) * t * t * total


def _dd3_direct(a, b, c, t):
    """``(f[x, y] - f[y, z]) / (x - z)`` with ``x, z`` the farthest pair of nodes.

    Used when the scaled spread exceeds 1, so ``|x - z| t >= 1`` and the subtraction
    loses at most a small factor (about 3) of accuracy.
    """
    dab, dac, dbc = np.abs(a - b), np.abs(a - c), np.abs(b - c)
    # farthest pair (x, z), middle y
    use_ac = (dac >= dab) & (dac >= dbc)
    use_ab = ~use_ac & (dab >= dbc)
    x = np.where(use_ac, a, np.where(use_ab, a, b))
    z = np.where(use_ac, c, np.where(use_ab, b, c))
    y = np.where(use_ac, b, np.where(use_ab, c, a))
    return (dd2(x, y, t) - dd2(y, z, t)) / (x - z)
