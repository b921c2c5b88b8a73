"""Exceedance probabilities and level-crossing rates from exact cumulants.

* :func:`gaussian_exceedance` — ``P(|X| > u)`` of a centred Gaussian of the exact variance;
* :func:`edgeworth_exceedance` — the same with the first Edgeworth corrections from the
  exact skewness and excess kurtosis;
* :func:`rice_upcrossings` — Rice's formula for the mean rate of upcrossings of ``+u`` by a
  stationary, mean-square differentiable Gaussian process, per hour.

All three are elementwise (NumPy broadcasting) and return NaN where an input is NaN.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.special

__all__ = ["edgeworth_exceedance", "gaussian_exceedance", "rice_upcrossings"]

_SECONDS_PER_HOUR = 3600.0


def _standard(variance, threshold):
    var = np.asarray(variance, dtype=float)
    u = np.asarray(threshold, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(u) / np.sqrt(var)


def gaussian_exceedance(variance, threshold):
    """``P(|X| > u) = erfc(u / sqrt(2 Var X))`` for a centred Gaussian ``X``.

    Parameters
    ----------
    variance : array_like
        ``Var X`` (unit^2, e.g. Hz^2 for frequencies).
    threshold : array_like
        ``u > 0`` (unit of X, e.g. Hz).

    Returns
    -------
    ndarray
        The two-sided tail probability (1).

    Examples
    --------
    >>> round(float(gaussian_exceedance(1.0, 1.96)), 4)
    0.05
    """
    z = _standard(variance, threshold)
    return scipy.special.erfc(z / math.sqrt(2.0))


def edgeworth_exceedance(variance, skewness, kurtosis, threshold):
    """``P(|X| > u)`` with the Edgeworth corrections of order ``kappa_3^2`` and ``kappa_4``.

    The Edgeworth expansion of the distribution function of ``X / sigma`` to second order,
    ``F(z) = Phi(z) - phi(z) [g1 He2(z)/6 + g2 He3(z)/24 + g1^2 He5(z)/72]`` (``g1`` the
    standardized skewness, ``g2`` the excess kurtosis, ``He_n`` Hermite polynomials), gives
    for the two-sided tail (the ``g1`` term cancels between the two sides)

    ``P(|X| > u) = erfc(z / sqrt 2) + phi(z) [g2 He3(z) / 12 + g1^2 He5(z) / 36]``,
    ``z = u / sigma``, ``He3 = z^3 - 3z``, ``He5 = z^5 - 10 z^3 + 15 z``,

    clipped to ``[0, 1]`` (a truncated expansion is not a probability far in the tail).

    Parameters
    ----------
    variance : array_like
        ``Var X`` (unit^2).
    skewness, kurtosis : array_like
        ``kappa_3 / kappa_2^{3/2}`` and the excess kurtosis ``kappa_4 / kappa_2^2`` (1).
    threshold : array_like
        ``u > 0`` (unit of X).

    Returns
    -------
    ndarray
        The corrected two-sided tail probability (1).

    Examples
    --------
    >>> float(edgeworth_exceedance(1.0, 0.0, 0.0, 2.0)) == float(gaussian_exceedance(1.0, 2.0))
    True
    """
    z = _standard(variance, threshold)
    g1 = np.asarray(skewness, dtype=float)
    g2 = np.asarray(kurtosis, dtype=float)
    density = np.exp(-0.5 * z**2) / math.sqrt(2.0 * math.pi)
    he3 = z**3 - 3.0 * z
    he5 = z**5 - 10.0 * z**3 + 15.0 * z
    tail = gaussian_exceedance(variance, threshold) + density * (
        g2 * he3 / 12.0 + g1**2 * he5 / 36.0
    )
    return np.clip(tail, 0.0, 1.0)


def rice_upcrossings(variance, derivative_variance, threshold):
    """Mean upcrossing rate of ``+u`` per hour by Rice's formula (Gaussian process).

    ``nu = (1 / 2 pi) sqrt(Var X' / Var X) exp(-u^2 / (2 Var X)) * 3600``.

    Parameters
    ----------
    variance : array_like
        ``Var X`` (unit^2).
    derivative_variance : array_like
        ``Var X'`` (unit^2 / s^2); ``inf`` (a process that is not mean-square
        differentiable, e.g. a first-order source node's frequency) gives NaN.
    threshold : array_like
        ``u`` (unit of X).

    Returns
    -------
    ndarray
        Upcrossings of ``+u`` per hour (1/h); NaN where ``Var X'`` is infinite.

    Examples
    --------
    >>> round(float(rice_upcrossings(1.0, (2 * np.pi) ** 2, 0.0)), 6)  # one per second
    3600.0
    """
    var = np.asarray(variance, dtype=float)
    dvar = np.asarray(derivative_variance, dtype=float)
    u = np.asarray(threshold, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.sqrt(dvar / var) / (2.0 * math.pi) * np.exp(-0.5 * u**2 / var)
    return np.where(np.isfinite(dvar), rate * _SECONDS_PER_HOUR, np.nan)
