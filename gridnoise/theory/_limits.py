"""Correct asymptotic forms where the paper's printed ones differ (see ``docs/theory.md``)."""

from __future__ import annotations

import math

import numpy as np

from ._green import green_functions
from ._modes import Modes, as_laplacian, laplacian_modes

__all__ = ["multisource_moments", "paper_kernel_prefactor", "short_tau_cumulant"]


def _modes(L) -> Modes:
    return L if isinstance(L, Modes) else laplacian_modes(as_laplacian(L))


def short_tau_cumulant(L, sources, sigma: float, a_p: float, p: int, tau0: float, d: float):
    """White-noise limit of the p-th cumulant for ``m = 0``, Lévy-driven OU noise.

    ``kappa_p(delta theta_i) -> p a_p sigma^p tau0^{p-1} d^{1-p} sum_s G_p(s, i)`` as
    ``tau0 -> 0`` at fixed stationary ``sigma, a_p`` of ``delta P`` (``a_2 = 1``). The OU
    impulse response tends to ``tau0 delta(t)`` and ``c_p = p a_p sigma^p / tau0``. It
    replaces the paper's prefactors 3/2 (``eq:skew_coupled``), 1 (``eq:kurts``) and 2/3
    (``eq:kurtosis_coupled``) by 3, 3 and 4; for p = 2 it is ``eq:varshort`` at m = 0.

    Parameters
    ----------
    L : ndarray, sparse or Modes
        Laplacian (pu) or its unweighted :func:`laplacian_modes`.
    sources : int or array_like of int
        Independent, identically distributed sources.
    sigma, a_p : float
        Standard deviation (pu) and standardized p-th cumulant of ``delta P``.
    p : int
        Order >= 2.
    tau0 : float
        s.
    d : float
        Uniform damping, pu s.

    Returns
    -------
    ndarray (N,)
        rad^p.
    """
    g = green_functions(_modes(L), np.atleast_1d(sources), (p,))[p]
    return p * a_p * sigma**p * tau0 ** (p - 1) * d ** (1 - p) * g.sum(axis=0)


def multisource_moments(L, sources, sigma: float, a4: float):
    """Long-``tau0`` second/fourth cumulants and fourth moment for M independent sources.

    The correct form of paper ``eq_momentsM`` (whose label reads ``tau0 -> 0``; built, as
    it is, from ``G_1`` it is the ``tau0 -> inf`` limit, uniform damping):

    ``kappa_2 = sigma^2 sum_s G_1(s,i)^2``, ``kappa_4 = a_4 sigma^4 sum_s G_1(s,i)^4``,
    ``<theta^4> = kappa_4 + 3 kappa_2^2
    = (a_4 + 3) sigma^4 sum_s G_1^4 + 6 sigma^4 sum_{s<t} G_1(s)^2 G_1(t)^2``.

    Returns
    -------
    kappa2, kappa4, moment4 : ndarray (N,)
        rad^2, rad^4, rad^4.
    """
    g = sigma * green_functions(_modes(L), np.atleast_1d(sources), (1,))[1]
    kappa2 = (g**2).sum(axis=0)
    kappa4 = a4 * (g**4).sum(axis=0)
    return kappa2, kappa4, kappa4 + 3.0 * kappa2**2


def paper_kernel_prefactor(p: int) -> float:
    """White-noise prefactor ``p! / ((p-1)!)^2`` of the paper's correlators.

    Under ``eq:2pcorr``-``eq:4pcorr`` (``prod_{k<l} exp(-|t_k - t_l|/tau0)``) the p-th
    cumulant tends to ``C_p a_p sigma^p tau0^{p-1} int g^p`` with
    ``C_p = int prod_{k<l} exp(-|t_k - t_l|) d^{p-1}t = p! / prod_{j=2}^p (j-1)(p-j+1)``:
    2, 3/2, 2/3 for p = 2, 3, 4. A Lévy-driven OU process has ``C_p = p``.
    """
    return math.factorial(p) / math.factorial(p - 1) ** 2
