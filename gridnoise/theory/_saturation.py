"""The M -> infinity limit of correlated sources: the common factor's response alone.

With ``delta P_s = sqrt(rho) C + sqrt(1 - rho) I_s`` (:mod:`._correlation`) the common
factor's share of ``kappa_p(delta theta_i)`` grows like ``M^p`` and the independent parts'
like ``M``, so for ``rho > 0`` the standardized cumulants of ``delta theta_i`` tend, as
``M -> inf`` at a fixed distribution of the sources, to those of the common factor's
response ``H_i = sum_s h_{s,i}`` alone:

``lambda_p(i) = a~_p (p / tau0) int_0^inf H_i^p du / [(2 / tau0) int_0^inf H_i^2 du]^{p/2}``

with ``a~_p = a_p / (rho^{p/2} + (1 - rho)^{p/2})`` (``docs/theory.md``). For
``tau0 -> inf`` ``H_i -> G~_i exp(-t/tau0)``, ``G~_i = sum_s G~_1(s, i)``
(:func:`damped_green_function`), and ``lambda_p -> a~_p sign(G~_i)^p``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._correlation import check_correlation, correlated_problem
from ._exact import DEFAULT_TOL, parse_problem, standardize, stationary_cumulants

__all__ = ["common_factor_limit"]


def common_factor_limit(
    L,
    m,
    d,
    sources,
    tau0: float,
    rates: Mapping | None = None,
    *,
    source_cumulants: Mapping | None = None,
    correlation: float,
    tol: float = DEFAULT_TOL,
    **options,
) -> tuple[np.ndarray, np.ndarray]:
    """Skewness and excess kurtosis of the angles that correlated sources saturate at.

    The standardized cumulants of the common factor's response alone (module docstring),
    the limit of :func:`stationary_cumulants` with ``correlation`` as the sources are
    repeated ``M -> inf`` times (the same buses in the same proportions).

    Parameters
    ----------
    L, m, d, sources, tau0, rates, source_cumulants, tol
        As for :func:`stationary_cumulants` (each source's marginal law, one for all).
    correlation : float
        rho in (0, 1).
    **options
        ``modes``, ``system``, ``angle_reference`` of :func:`stationary_cumulants`.

    Returns
    -------
    skewness, kurtosis : ndarray, shape (N,)
        Dimensionless; NaN where the common factor does not move node i.
    """
    rho = check_correlation(correlation)
    if rho == 0.0:
        raise ValueError("correlation must be > 0: independent sources saturate at 0")
    A, _m, _d, src, orders, tau0 = parse_problem(L, m, d, sources, tau0, (2, 3, 4))
    patterns, c, kap = correlated_problem(src, A.shape[0], rates, source_cumulants, orders, rho)
    common = patterns[:, -1:] / np.sqrt(rho)  # the common factor's pattern, sum_s e_s
    k = stationary_cumulants(A, m, d, common, tau0, c, source_cumulants=kap, tol=tol, **options)
    with np.errstate(divide="ignore", invalid="ignore"):
        _var, skew, kurt = standardize(k)
    return skew, kurt
