"""Berry–Esseen under correlated sources: the common factor's part and the saturation level.

With the common-factor model of ``sources: {correlation: ρ}``, ``δP_s = √ρ C + √(1−ρ) I_s``,
where C and every I_s carry the same σ and the component standardized cumulants
``ã_p = a_p / (ρ^{p/2} + (1−ρ)^{p/2})``, the angle at node i is the sum of the response to
C (injected at every source bus at once) and the responses to the independent I_s:

    κ_p(i) = σ^p ã_p [ρ^{p/2} K_p^C(i) + (1−ρ)^{p/2} Σ_s K_p^s(i)],

K_p the integral of the p-th power of the impulse response (Campbell's theorem; at long τ0
K_p^C = (Σ_s G1(s, i))^p and K_p^s = G1(s, i)^p). The independent part's standardized
cumulants fall as M grows (Berry–Esseen); the common part's do not. Where the common
factor dominates the variance the standardized cumulants tend to those of its response,

    γ_p^C(i) = ã_p K_p^C(i) / K_2^C(i)^{p/2},

which at long τ0 is ã_p (kurtosis) and ã_3 sign(Σ_s G1(s, i)) (skewness). How close a node
gets is its common share of the variance, w(i) = ρ K_2^C / [ρ K_2^C + (1−ρ) Σ_s K_2^s]:
the common part of γ_p is γ_p^C w^{p/2}, the floor left once the independent part has
averaged out. With M equal Green's functions w = ρM / (ρM + 1 − ρ) → 1 and

    γ_p(M) = ã_p [(1−ρ)^{p/2} M + ρ^{p/2} M^p] / [(1−ρ) M + ρ M²]^{p/2} → ã_p.

On a grid with angles relative to the network mean, the uniform part of the common
injection only moves the grid's frequency, so for distinct, randomly placed source buses
Σ_s G1(s, i) does not grow like M: on case300 the typical node's w stays about ρ up to
M = 64 and falls to 0 as the sources cover the grid (Σ over all buses of G1(s, i) is 0).
The common-dominated level is reached where the same buses carry ever more sources
(``gridnoise.theory.common_factor_limit``), not by spreading them (see ``docs/paper.md``).

:func:`common_factor` separates the two parts exactly from a store's theory columns when
its ``correlation`` axis holds ρ = 0 next to ρ > 0 (the placements are the same at every
ρ): κ_p(0) gives the independent sum, κ_p(ρ) the rest.
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr
from scipy import stats

from ._common import injected_cumulants, reads_store

__all__ = ["CORRELATION", "common_factor", "component_scale", "saturation_fit"]

logger = logging.getLogger(__name__)

#: The sweep axis of the source correlation ρ (``sources: {correlation: ...}``).
CORRELATION = "correlation"
_ORDER = {"skewness": 3, "kurtosis": 4}


def component_scale(p: int, correlation):
    """ρ^{p/2} + (1−ρ)^{p/2}: a_p over the component standardized cumulant ã_p.

    Parameters
    ----------
    p : int
        Cumulant order.
    correlation : float or array_like
        ρ (dimensionless, 0 ≤ ρ < 1).

    Examples
    --------
    >>> float(component_scale(4, 0.5))
    0.5
    """
    return correlation ** (p / 2.0) + (1.0 - correlation) ** (p / 2.0)


@reads_store
def common_factor(ds: xr.Dataset) -> xr.Dataset:
    """The common factor's part of the theory at every node, from the store's theory columns.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract with a ``correlation`` axis holding 0 and
        ``theory_variance``, ``theory_skewness``, ``theory_kurtosis``.

    Returns
    -------
    xarray.Dataset
        Over the store's dimensions, ``correlation`` > 0 only: ``common_skewness`` and
        ``common_kurtosis``, the standardized cumulants γ_p^C = ã_p K_p^C / (K_2^C)^{p/2}
        of the common factor's response alone (the level the standardized cumulants tend
        to where the common factor dominates; dimensionless), ``common_share``, its
        share w of the angle variance (dimensionless, 0 … 1), and ``common_part_skewness``,
        ``common_part_kurtosis``, its part of the standardized cumulants, γ_p^C w^{p/2}
        (what remains once the independent part has averaged out). Lazy when the input is.

    Raises
    ------
    KeyError
        If the dataset has no ``correlation`` axis with ρ = 0, or no theory columns.
    """
    if CORRELATION not in ds.dims or not bool((ds[CORRELATION] == 0).any()):
        raise KeyError(
            "common_factor needs a 'correlation' axis that holds 0 (the independent part)"
        )
    for name in ("theory_variance", "theory_skewness", "theory_kurtosis"):
        if name not in ds:
            raise KeyError(f"common_factor needs the theory column {name!r}")
    rho = ds[CORRELATION].where(ds[CORRELATION] > 0, drop=True)
    zero = ds.sel({CORRELATION: 0.0}, drop=True)
    corr = ds.sel({CORRELATION: rho})
    var0, var = zero["theory_variance"], corr["theory_variance"]
    k2c = (var - (1 - rho) * var0) / rho
    a3, a4 = injected_cumulants(ds)
    out = {}
    for stat, a in (("skewness", a3), ("kurtosis", a4)):
        p = _ORDER[stat]
        kp0 = zero[f"theory_{stat}"] * var0 ** (p / 2) / a
        kp = corr[f"theory_{stat}"] * var ** (p / 2) * component_scale(p, rho) / a
        kpc = (kp - (1 - rho) ** (p / 2) * kp0) / rho ** (p / 2)
        gamma = (a / component_scale(p, rho)) * kpc / k2c ** (p / 2)
        out[f"common_{stat}"] = xr.where(a == 0, 0.0, gamma).assign_attrs(
            units="1",
            long_name=f"standardized {stat} of the common factor's response",
        )
        out[f"common_part_{stat}"] = (
            out[f"common_{stat}"] * (rho * k2c / var) ** (p / 2)
        ).assign_attrs(
            units="1",
            long_name=f"common factor's part of the {stat}: its cumulant over the total variance^(p/2)",
        )
    out["common_share"] = (rho * k2c / var).assign_attrs(
        units="1", long_name="common factor's share of the angle variance"
    )
    return xr.Dataset(out)


def saturation_fit(m, y, stderr=None, order: int = 4, confidence: float = 0.95) -> dict:
    """Fit y(M) = A M^(−q) + S with q = 1/2 (p = 3) or 1 (p = 4): amplitude and saturation.

    Weighted least squares in x = M^(−q) with weights 1/stderr² where every point has a
    finite, positive standard error (else unweighted), the scale of the errors taken from
    the residuals; Student-t interval with n − 2 degrees of freedom.

    Parameters
    ----------
    m : array_like
        Numbers of sources M (> 0).
    y : array_like
        |skewness| or excess kurtosis at each M (dimensionless).
    stderr : array_like, optional
        Standard errors of `y`.
    order : {3, 4}
        Cumulant order: 3 (skewness, q = 1/2) or 4 (kurtosis, q = 1).
    confidence : float
        Two-sided confidence level of the intervals.

    Returns
    -------
    dict
        ``saturation`` S, ``saturation_stderr``, ``saturation_ci_low``,
        ``saturation_ci_high``, ``amplitude`` A and ``n`` (points used). NaN with fewer
        than two points; standard error and interval NaN with two.

    Examples
    --------
    >>> fit = saturation_fit([1, 4, 16, 64], [3.0, 1.5, 0.75, 0.375], order=3)
    >>> round(fit["saturation"], 12) + 0.0, round(fit["amplitude"], 12)  # + 0.0: no -0.0
    (0.0, 3.0)
    """
    q = 0.5 if order == 3 else 1.0
    m, y = np.asarray(m, float).ravel(), np.asarray(y, float).ravel()
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.ones_like(y) if stderr is None else np.asarray(stderr, float).ravel() ** -2.0
    ok = np.isfinite(m) & (m > 0) & np.isfinite(y)
    if not (np.isfinite(w[ok]).all() and (w[ok] > 0).all()):
        w = np.ones_like(y)
    x, y, w = m[ok] ** -q, y[ok], w[ok]
    w = w / w.max() if w.size else w  # the error scale comes from the residuals
    n = x.size
    out = dict.fromkeys(
        ("saturation", "saturation_stderr", "saturation_ci_low", "saturation_ci_high", "amplitude"),
        np.nan,
    )
    out["n"] = n
    if n < 2 or np.ptp(x) == 0:
        return out
    design = np.stack([x, np.ones_like(x)], axis=1) * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(design, y * np.sqrt(w), rcond=None)
    out["amplitude"], out["saturation"] = float(coef[0]), float(coef[1])
    if n > 2:
        resid = y * np.sqrt(w) - design @ coef
        scale2 = float(resid @ resid) / (n - 2)
        cov = scale2 * np.linalg.pinv(design.T @ design)
        se = float(np.sqrt(cov[1, 1]))
        half = stats.t.ppf(0.5 + confidence / 2, n - 2) * se
        out["saturation_stderr"] = se
        out["saturation_ci_low"] = out["saturation"] - half
        out["saturation_ci_high"] = out["saturation"] + half
    return out
