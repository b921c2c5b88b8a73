"""Correlated sources: the common factor as one more source injected at every source bus.

The feed-in of source s is ``delta P_s = sqrt(rho) C + sqrt(1 - rho) I_s`` with C and
every ``I_s`` independent Lévy-driven OU processes of one tau0 and sigma and the same
standardized cumulants ``a~_p = a_p / (rho^{p/2} + (1 - rho)^{p/2})`` (so that each
``delta P_s`` has the configured ``a_p``; ``a~_2 = a_2``). The response is linear, so
``delta theta_i = sqrt(1 - rho) sum_s (h_s * I_s) + sqrt(rho) (sum_s h_s) * C`` and

``kappa_p(delta theta_i) = c~_p [(1 - rho)^{p/2} sum_s int h_{s,i}^p
+ rho^{p/2} int (sum_s h_{s,i})^p]``,

``c~_p = c_p / (rho^{p/2} + (1 - rho)^{p/2})``: S + 1 independent components with the
injection patterns ``sqrt(1 - rho) e_s`` and ``sqrt(rho) sum_s e_s`` (columns of an
``(N, S + 1)`` matrix, which the theory engine takes in place of node indices).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_correlation", "component_scale", "correlated_problem"]


def check_correlation(correlation) -> float:
    """``float(correlation)``; ValueError unless ``0 <= correlation < 1``."""
    rho = float(correlation)
    if not (math.isfinite(rho) and 0.0 <= rho < 1.0):
        raise ValueError(f"correlation must lie in [0, 1), got {correlation!r}")
    return rho


def component_scale(p: int, correlation: float) -> float:
    """``rho^{p/2} + (1 - rho)^{p/2}``: ``kappa_p(delta P_s) / kappa_p(component)`` (1 for p = 2)."""
    if p == 2:
        return 1.0
    return correlation ** (p / 2.0) + (1.0 - correlation) ** (p / 2.0)


def correlated_problem(src, n: int, rates, source_cumulants, orders, correlation):
    """``(patterns, rates, source_cumulants)`` of the S + 1 independent components.

    Parameters
    ----------
    src : ndarray of int, shape (S,)
        Source nodes (repeated entries: several sources at one node).
    n : int
        Number of nodes N.
    rates, source_cumulants : mapping {p: value} or None
        Per-source marginal ``c_p`` or ``kappa_p(delta P_s)`` (scalars or one per source,
        all sources alike).
    orders : tuple of int
        Cumulant orders.
    correlation : float
        rho in [0, 1).

    Returns
    -------
    patterns : ndarray, shape (N, S + 1)
        ``sqrt(1 - rho) e_s`` for each source, then ``sqrt(rho) sum_s e_s``.
    rates, source_cumulants : mapping or None
        The components' values, ``value / component_scale(p, rho)`` (scalars).

    Raises
    ------
    ValueError
        If the sources' marginals differ (the common-factor model needs one law), or
        ``src`` is already a pattern matrix.
    """
    if src.ndim != 1:
        raise ValueError("correlation > 0 needs source node indices, not injection patterns")
    patterns = np.zeros((n, src.size + 1))
    patterns[src, np.arange(src.size)] = math.sqrt(1.0 - correlation)
    np.add.at(patterns[:, -1], src, math.sqrt(correlation))
    return (
        patterns,
        _components(rates, "rates", orders, src.size, correlation),
        _components(source_cumulants, "source_cumulants", orders, src.size, correlation),
    )


def _components(mapping, name, orders, n_src, correlation):
    if mapping is None:
        return None
    out = {}
    for p in orders:
        if p not in mapping:
            raise ValueError(f"{name} lacks orders {[p]} (has {sorted(mapping)})")
        values = np.broadcast_to(np.asarray(mapping[p], dtype=float), (n_src,))
        if np.ptp(values) > 1e-12 * np.max(np.abs(values)):
            raise ValueError(
                f"correlation > 0 needs one law for every source: {name}[{p}] differs "
                "between sources"
            )
        out[p] = float(values[0]) / component_scale(p, correlation)
    return out
