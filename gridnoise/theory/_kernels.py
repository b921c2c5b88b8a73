"""Compiled (numba) loops of the exact theory's time quadrature.

Two passes that numpy can only write with temporaries the size of their input: the
weighted power sums of the sampled response (``sum_j w_j h_j^p`` for every p at once,
one read of ``h``) and the node-relative amplitude bound of every mode (two reads of
the output weights ``Y`` per source, instead of four with two ``(N, K)`` temporaries).
Single-threaded (a sweep runs one job per core); no fastmath, so every sum is in the
order of the loops.
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["cosines", "mode_amplitudes", "power_sums"]


@nb.njit(cache=True)
def power_sums(h, weights, out):  # pragma: no cover - compiled
    """``out[p - 2, q, c] += sum_r weights[q, r] * h[r, c]**p`` for p = 2 .. P + 1.

    Parameters
    ----------
    h : ndarray (rows, cols)
        Response at the quadrature nodes (rows) for each (source, node) column.
    weights : ndarray (n_w, rows)
        Quadrature weights (the rule, and its step-2h sub-rule if any).
    out : ndarray (P, n_w, cols)
        Accumulated in place; ``P`` is the highest order minus one.
    """
    rows, cols = h.shape
    n_w = weights.shape[0]
    n_p = out.shape[0]
    power = np.empty(cols)
    for r in range(rows):
        for c in range(cols):
            power[c] = h[r, c] * h[r, c]
        for k in range(n_p):
            for q in range(n_w):
                w = weights[q, r]
                for c in range(cols):
                    out[k, q, c] += w * power[c]
            if k + 1 < n_p:
                for c in range(cols):
                    power[c] *= h[r, c]


@nb.njit(cache=True)
def mode_amplitudes(Y, weight, scale):  # pragma: no cover - compiled
    """Node-relative amplitude bound of every mode (see ``_exact._amplitudes``).

    ``scale[i] <- max(scale[i], max_k |Y[i, k]| weight[k])`` in place, then
    ``a_k = weight[k] max_i |Y[i, k]| / scale[i]`` (rows with ``scale = 0`` skipped).

    Parameters
    ----------
    Y : ndarray (N, K), float or complex
        Output weights.
    weight : ndarray (K,)
        Per-mode bound of ``|phi_k X_ks|`` (s).
    scale : ndarray (N,)
        The nodes' scale so far (``max_s |g0_is|``), updated in place.

    Returns
    -------
    ndarray (K,)
    """
    n, k = Y.shape
    for i in range(n):
        m = scale[i]
        for j in range(k):
            v = abs(Y[i, j]) * weight[j]
            m = max(m, v)
        scale[i] = m
    amp = np.zeros(k)
    for i in range(n):
        if scale[i] > 0.0:
            inv = 1.0 / scale[i]
            for j in range(k):
                amp[j] = max(amp[j], abs(Y[i, j]) * inv)
    return amp * weight


#: 2 pi split for the Cody-Waite reduction: ``_TWO_PI_HI`` has 8 significant bits, so
#: ``k * _TWO_PI_HI`` is exact for ``|k| < 2**45``.
_TWO_PI_HI = 6.28125
_TWO_PI_LO = 0.0019353071795864769253
_INV_TWO_PI = 0.15915494309189535
_HALF_PI = 1.5707963267948966
# sin(x)/x = p(x^2) on |x| <= pi/2 (the coefficients of gridnoise.dynamics' fast_sin):
# approximation error 2e-18, evaluation error ~1 ulp.
_S = (
    -0.16666666666666666,
    0.008333333333333224,
    -0.00019841269841219342,
    2.7557319212772887e-06,
    -2.5052107014983092e-08,
    1.6058946524929673e-10,
    -7.643161454345807e-13,
    2.722894354433937e-15,
)


@nb.njit(cache=True)
def cosines(t, omega, phase, amplitude, out):  # pragma: no cover - compiled
    """``out[j, k] = amplitude[k] * cos(omega[k] * t[j] + phase[k])``.

    The argument is rounded as numpy rounds ``np.outer(t, omega) + phase``, reduced to
    ``r`` in ``[-pi, pi]`` by two-part Cody-Waite (``k`` turns: ``k * _TWO_PI_HI`` exact,
    ``k * _TWO_PI_LO`` rounded to ``ulp(3e-4 x)``, i.e. 3e-4 of the argument's own
    rounding ``ulp(x)`` that ``np.cos`` inherits as well), and ``cos r = sin(pi/2 - |r|)``
    by the odd polynomial of degree 17 (error ~3e-16). Measured against ``np.cos`` at
    ``|x| <= 4e4``: 1.5e-15. Branch-free, so the loop over k vectorises (numpy's float64
    ``cos`` calls libm per element: 5.9 against 52 ns per element here).
    """
    n_t, k = out.shape
    for j in range(n_t):
        tj = t[j]
        for m in range(k):
            x = omega[m] * tj + phase[m]
            turns = np.floor(x * _INV_TWO_PI + 0.5)
            r = (x - turns * _TWO_PI_HI) - turns * _TWO_PI_LO
            y = _HALF_PI - abs(r)
            s = y * y
            p = _S[7]
            p = p * s + _S[6]
            p = p * s + _S[5]
            p = p * s + _S[4]
            p = p * s + _S[3]
            p = p * s + _S[2]
            p = p * s + _S[1]
            p = p * s + _S[0]
            out[j, m] = amplitude[m] * (y + y * (s * p))
