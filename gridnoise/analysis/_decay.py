"""Distance decay of non-Gaussianity away from the noise sources.

For short noise correlation times the reference paper finds that voltage-angle skewness
and kurtosis decay fast (seemingly exponentially) with the distance to the noisy node
before saturating (Sec. III D, Eq. (eq:kurts) and Fig. G), while for long correlation
times they keep the noise's values over the whole network (Eq. (eq_moments)); equations
are cited by their LaTeX labels. :func:`distance_decay` measures this from a store.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Sequence

import numpy as np
import xarray as xr
from scipy import optimize, stats

from ._common import (
    STATISTIC_ORDER,
    Source,
    binned_moments,
    choice,
    injected_cumulants,
    mean_and_stderr,
    reads_store,
    statistic_values,
)

__all__ = ["Metric", "distance_decay", "fit_exponential_decay"]

logger = logging.getLogger(__name__)

_FIT_NAMES = (
    "decay_length",
    "decay_length_stderr",
    "decay_length_ci_low",
    "decay_length_ci_high",
    "amplitude",
    "offset",
)


class Metric(enum.StrEnum):
    """Distance to the nearest source: graph hops or resistance distance."""

    HOPS = "hops"
    RESISTANCE = "resistance"


def _linear_solutions(e, y, w, offset):
    """Best (A, c) ≥ 0 and χ² of y ≈ A e + c for each row of the basis e (closed form)."""
    sw, sy, syy = w.sum(), (w * y).sum(), (w * y * y).sum()
    se, see, sey = (w * e).sum(-1), (w * e * e).sum(-1), (w * e * y).sum(-1)

    def chi2(a, c):
        return syy - 2 * a * sey - 2 * c * sy + a * a * see + 2 * a * c * se + c * c * sw

    with np.errstate(divide="ignore", invalid="ignore"):
        a_only = np.clip(sey / see, 0.0, None)
        cands = [(a_only, np.zeros_like(a_only))]
        if offset:
            det = see * sw - se**2
            a_full, c_full = (sey * sw - se * sy) / det, (see * sy - se * sey) / det
            ok = (a_full >= 0) & (c_full >= 0) & (det > 1e-12 * see * sw)
            cands.append((np.where(ok, a_full, np.nan), np.where(ok, c_full, np.nan)))
            c_only = np.full_like(a_only, max(sy / sw, 0.0))
            cands.append((np.zeros_like(a_only), c_only))
    chis = np.array([np.where(np.isfinite(a), chi2(a, c), np.inf) for a, c in cands])
    best = np.argmin(chis, axis=0)
    pick = np.arange(best.size)
    a = np.array([a for a, _ in cands])[best, pick]
    c = np.array([c for _, c in cands])[best, pick]
    return a, c, chis[best, pick]


def _rate_covariance(r, y, w, a, k, c, offset, chi2):
    """Covariance of (A, k[, c]) from the Jacobian, scaled by the reduced χ²."""
    e = np.exp(-k * r)
    cols = [e, -a * r * e] + ([np.ones_like(r)] if offset else [])
    jac = np.stack(cols, axis=1) * np.sqrt(w)[:, None]
    dof = r.size - jac.shape[1]
    try:
        cov = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return np.inf
    var_k = cov[1, 1] * max(chi2, 0.0) / dof
    return np.sqrt(var_k) if np.isfinite(var_k) and var_k >= 0 else np.inf


def _decay_gain(r, y, w, a, k, c, flat) -> bool:
    """Whether the decay fits better than the constant by more than χ²'s rounding error.

    Both χ² are summed from residuals (no cancellation); each carries a rounding error
    below ``n ε Σ w y²`` (n points, ε the double epsilon), so a gain under 64 times that
    is a tie, decided for the constant on every machine: on a flat curve χ²(k) is flat
    to rounding, and which k the minimiser returns depends on the floating-point path.
    """
    chi2_fit = float(np.sum(w * (y - a * np.exp(-k * r) - c) ** 2))
    chi2_flat = float(np.sum(w * (y - flat) ** 2))
    rounding = 64.0 * y.size * np.finfo(float).eps * float(np.sum(w * y * y))
    return chi2_flat - chi2_fit > rounding


def fit_exponential_decay(r, y, sigma=None, *, offset: bool = True, confidence: float = 0.95):
    """Fit y(r) = A exp(−r/ℓ) + c (or without c) by weighted least squares.

    The fit is done in the decay rate k = 1/ℓ ≥ 0 with A, c ≥ 0, by variable projection:
    for each k the best (A, c) is linear least squares in closed form, and the profile
    χ²(k) is minimised over a log-spaced grid of k (and k = 0) refined by Brent's method.
    A flat curve gives k = 0, i.e. ℓ = ∞, instead of a failed fit. The covariance of
    (A, k, c) comes from the Jacobian at the optimum scaled by the reduced χ² (`sigma` only
    sets relative weights). The interval on ℓ is the image of the normal interval
    k ± z·s_k, whose upper end is ∞ when it reaches k ≤ 0. A curve is flat — ℓ = ∞ with
    the interval [0, ∞], amplitude 0 and the weighted mean as offset — when the fitted
    amplitude is zero or the decay lowers χ² (summed from residuals) by no more than its
    rounding error, 64 n ε Σ w y²: a criterion that does not depend on the machine's
    floating-point path.

    Parameters
    ----------
    r : array_like
        Distances (hops, or resistance distance).
    y : array_like
        Values (e.g. normalized |skewness|); non-finite points are dropped.
    sigma : array_like, optional
        Standard errors of `y` (relative weights); non-positive or non-finite entries are
        replaced by the median of the others, and all-missing means unweighted.
    offset : bool
        Fit the saturation level c as well (default) or force c = 0.
    confidence : float
        Two-sided confidence level of the interval on ℓ.

    Returns
    -------
    dict
        ``decay_length`` ℓ, ``decay_length_stderr`` (delta method, s_k/k²),
        ``decay_length_ci_low``, ``decay_length_ci_high`` in the unit of `r`, and
        ``amplitude`` A, ``offset`` c in the unit of `y`. NaN when fewer points than
        parameters plus one remain.

    Examples
    --------
    >>> r = np.arange(8.0)
    >>> fit = fit_exponential_decay(r, 0.7 * np.exp(-r / 2.5) + 0.05)
    >>> print(f"{fit['decay_length']:.4f} {fit['offset']:.4f}")
    2.5000 0.0500
    """
    r, y = np.asarray(r, float).ravel(), np.asarray(y, float).ravel()
    s = np.full_like(y, np.nan) if sigma is None else np.asarray(sigma, float).ravel()
    ok = np.isfinite(r) & np.isfinite(y)
    r, y, s = r[ok], y[ok], s[ok]
    npar = 3 if offset else 2
    out = dict.fromkeys(_FIT_NAMES, np.nan)
    if r.size < npar + 1 or np.ptp(r) == 0:
        return out
    good = np.isfinite(s) & (s > 0)
    s = np.where(good, s, np.median(s[good]) if good.any() else 1.0)
    w = 1.0 / s**2
    step = np.min(np.diff(np.unique(r)))
    grid = np.concatenate(
        [[0.0], np.logspace(np.log10(1e-3 / np.ptp(r)), np.log10(50.0 / step), 161)]
    )

    def profile(ks):
        return _linear_solutions(np.exp(-np.outer(ks, r)), y, w, offset)

    chis = profile(grid)[2]
    i = int(np.argmin(chis))
    k = grid[i]
    if 0 < i:
        lo, hi = np.log(grid[max(i - 1, 1)]), np.log(grid[min(i + 1, grid.size - 1)])
        res = optimize.minimize_scalar(
            lambda lk: profile(np.array([np.exp(lk)]))[2][0],
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-10},
        )
        if res.fun <= chis[i]:
            k = float(np.exp(res.x))
    a, c, chi2 = (v[0] for v in profile(np.array([k])))
    flat = max(float(np.sum(w * y) / np.sum(w)), 0.0)  # the best constant (k = 0) fit
    if k == 0 or a <= 1e-9 * np.max(np.abs(y)) or not _decay_gain(r, y, w, a, k, c, flat):
        k, sk = 0.0, np.inf  # flat: the rate is unidentified
        a, c = (0.0, flat) if offset else (flat, 0.0)
    else:
        sk = _rate_covariance(r, y, w, a, k, c, offset, chi2)
    z = stats.norm.ppf(0.5 + confidence / 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        out["decay_length"] = 1.0 / k if k > 0 else np.inf
        out["decay_length_stderr"] = sk / k**2 if k > 0 else np.inf
        out["decay_length_ci_low"] = 1.0 / (k + z * sk)
        out["decay_length_ci_high"] = 1.0 / (k - z * sk) if k - z * sk > 0 else np.inf
    out["amplitude"] = a
    out["offset"] = c if offset else 0.0
    return out


def _distance(ds: xr.Dataset, metric: Metric) -> xr.DataArray:
    name = "distance" if metric is Metric.HOPS else "resistance_distance"
    if name not in ds:
        raise KeyError(
            f"metric={metric.value!r} needs the variable {name!r}, absent from the dataset"
        )
    r = ds[name].astype(float)
    return r.where(r >= 0)  # a negative distance marks a node without a path to a source


def _bin_edges(r: xr.DataArray, metric: Metric, bins) -> np.ndarray:
    if bins is not None and not np.isscalar(bins):
        return np.asarray(bins, float)
    rmax = float(r.max().compute())
    if not np.isfinite(rmax):
        raise ValueError("the dataset has no finite distance to a source")
    if metric is Metric.HOPS and bins is None:
        return np.arange(-0.5, np.floor(rmax) + 1.0)
    return np.linspace(0.0, rmax * (1 + 1e-9) + 1e-300, int(bins or 12) + 1)


def _onehot(r: xr.DataArray, edges: np.ndarray, centers: np.ndarray) -> xr.DataArray:
    lo = xr.DataArray(edges[:-1], dims="distance", coords={"distance": centers})
    hi = xr.DataArray(edges[1:], dims="distance", coords={"distance": centers})
    return (r >= lo) & (r < hi)


def _scale(ds: xr.Dataset, statistic: str) -> xr.DataArray | None:
    """|a_p| of the injected noise for a standardized statistic, None where unknown or zero."""
    if statistic == "variance":
        return None
    a = injected_cumulants(ds)[0 if statistic == "skewness" else 1]
    if bool(np.all(np.isfinite(a))) and bool(np.all(a != 0)):
        return abs(a)
    return None


def _statistic_curve(ds, statistic, source, r, onehot, normalize):
    x = abs(statistic_values(ds, statistic, source))
    scale = _scale(ds, statistic) if normalize else None
    if scale is not None:
        x = x / scale
    extra = {"r": r}
    err_name = f"{statistic}_stderr"
    if source is Source.SIMULATION and err_name in ds:
        extra["err"] = ds[err_name] / (1.0 if scale is None else scale)
    dims = [d for d in ("placement", "node") if d in x.dims]
    return binned_moments(x, onehot, dims, extra), scale is not None


def _fit_curves(curves: xr.Dataset, offset: bool, confidence: float) -> xr.Dataset:
    lead = [d for d in curves["value"].dims if d != "distance"]
    value = curves["value"].transpose(*lead, "distance").values
    err = curves["stderr"].transpose(*lead, "distance").values
    rmean = curves["distance_mean"].transpose(*lead, "distance").values
    shape = value.shape[:-1]
    fits = {name: np.full(shape, np.nan) for name in _FIT_NAMES}
    for idx in np.ndindex(shape):
        fit = fit_exponential_decay(
            rmean[idx], value[idx], err[idx], offset=offset, confidence=confidence
        )
        for name in _FIT_NAMES:
            fits[name][idx] = fit[name]
    coords = {d: curves[d] for d in lead}
    return xr.Dataset({name: (lead, arr) for name, arr in fits.items()}, coords=coords)


def _bootstrap(ds, statistics, source, r, edges, normalize, offset, n_boot, seed, confidence):
    """Percentile interval of ℓ from resampling (placement, node) points with replacement."""
    rng = np.random.default_rng(seed)
    lows, highs = [], []
    for stat in statistics:
        x = abs(statistic_values(ds, stat, source))
        scale = _scale(ds, stat) if normalize else None
        if scale is not None:
            x = x / scale
        lead = [d for d in ("inertia", "tau0", "n_sources") if d in x.dims]
        shape = tuple(x.sizes[d] for d in lead)
        lo, hi = np.full(shape, np.nan), np.full(shape, np.nan)
        for idx in np.ndindex(shape):
            sel = dict(zip(lead, idx, strict=True))
            xv = x.isel(sel).transpose("placement", "node").values.ravel()
            rsel = {d: i for d, i in sel.items() if d in r.dims}
            rv = np.broadcast_to(
                r.isel(rsel).transpose("placement", "node").values, x.isel(sel).shape
            ).ravel()
            b = np.digitize(rv, edges) - 1
            ok = np.isfinite(xv) & np.isfinite(rv) & (b >= 0) & (b < len(edges) - 1)
            xv, rv, b = xv[ok], rv[ok], b[ok]
            if xv.size < 4:
                continue
            ells = []
            for _ in range(n_boot):
                pick = rng.integers(0, xv.size, xv.size)
                n = np.bincount(b[pick], minlength=len(edges) - 1).astype(float)
                with np.errstate(invalid="ignore", divide="ignore"):
                    ym = np.bincount(b[pick], xv[pick], len(edges) - 1) / n
                    rm = np.bincount(b[pick], rv[pick], len(edges) - 1) / n
                ells.append(fit_exponential_decay(rm, ym, offset=offset)["decay_length"])
            ells = np.sort(np.asarray(ells)[~np.isnan(ells)])  # may hold inf (flat)
            if ells.size:
                alpha = 0.5 - confidence / 2
                lo[idx] = ells[int(np.floor(alpha * (ells.size - 1)))]
                hi[idx] = ells[int(np.ceil((1 - alpha) * (ells.size - 1)))]
        coords = {d: x[d] for d in lead}
        lows.append(xr.DataArray(lo, dims=lead, coords=coords))
        highs.append(xr.DataArray(hi, dims=lead, coords=coords))
    return xr.concat(lows, "statistic"), xr.concat(highs, "statistic")


@reads_store
def distance_decay(
    ds: xr.Dataset,
    *,
    variable: str | Sequence[str] = ("skewness", "kurtosis"),
    metric: str = "hops",
    source: str = "simulation",
    normalize: bool = True,
    bins=None,
    offset: bool = True,
    confidence: float = 0.95,
    bootstrap: int = 0,
    seed: int = 0,
) -> xr.Dataset:
    """Standardized cumulants against the distance to the nearest source, with a decay length.

    For each statistic, inertia profile, τ0 and number of sources M, the absolute
    per-node values |x| (over placements and nodes) are averaged in distance bins, and
    ``|x|(r) ≈ A exp(−r/ℓ) + c`` is fitted to the bin means, weighted by their standard
    errors (see :func:`fit_exponential_decay`). The paper predicts a finite ℓ for short τ0
    (Sec. III D, Fig. G) and none (ℓ = ∞, flat curves) for long τ0 (Eq. (eq_moments)).
    The decay is cleanest for M = 1: select it with ``.sel(n_sources=1)``. Absolute values
    of noisy values near zero are biased upwards (by about 0.8 stderr where the truth is 0);
    the offset c absorbs most of it.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract, in memory or dask-backed (``xarray.open_zarr``);
        only reductions over (placement, node) are computed.
    variable : str or sequence of str
        Statistics among ``"skewness"``, ``"kurtosis"`` (and ``"variance"``).
    metric : {"hops", "resistance"}
        Distance: the ``distance`` variable (hops to the nearest source, one bin per hop),
        or ``resistance_distance`` (binned; needs that variable).
    source : {"simulation", "theory"}
        Simulated values (masked where jobs are not done) or the ``theory_*`` variables.
    normalize : bool
        Divide by the injected |a3| (skewness) or |a4| (kurtosis) where those are known
        and non-zero (see :func:`~gridnoise.analysis.injected_cumulants`); the attribute
        ``normalized_statistics`` lists the statistics for which this was done.
    bins : int or array_like, optional
        Resistance-distance bins: a number of equal-width bins from 0 (default 12) or the
        bin edges. For hops, edges may be given; the default is one bin per hop.
    offset : bool
        Fit the saturation level c (default) or A exp(−r/ℓ) alone.
    confidence : float
        Confidence level of the interval on ℓ.
    bootstrap : int
        If positive, the interval on ℓ is instead the percentile interval of that many
        refits after resampling the (placement, node) points with replacement.
    seed : int
        Seed of the bootstrap resampling.

    Returns
    -------
    xarray.Dataset
        Dimensions ``statistic``, ``inertia``, ``tau0``, ``n_sources``, ``distance`` (bin
        centres). Variables ``value`` (bin mean of |x|, normalized where possible),
        ``stderr`` (standard error of that mean over nodes; for a bin of one node, the
        measurement standard error), ``n_points`` (points per bin), ``distance_mean`` (mean
        distance of the points in a bin), and fit results over (statistic, inertia, tau0,
        n_sources): ``decay_length`` ℓ with ``decay_length_stderr``,
        ``decay_length_ci_low``, ``decay_length_ci_high`` (in hops, or the unit of the
        resistance distance), ``amplitude`` A and ``offset`` c. The values are computed
        (numpy-backed).

    Raises
    ------
    ValueError
        For an unknown `metric` or `source`.
    KeyError
        If a needed variable is missing.
    """
    metric = choice(Metric, metric, "metric")
    source = choice(Source, source, "source")
    statistics = [variable] if isinstance(variable, str) else list(variable)
    for stat in statistics:
        if stat not in STATISTIC_ORDER:
            raise ValueError(f"variable={stat!r} is not one of {', '.join(STATISTIC_ORDER)}")
    r = _distance(ds, metric)
    edges = _bin_edges(r, metric, bins)
    centers = 0.5 * (edges[:-1] + edges[1:])
    if metric is Metric.HOPS and bins is None:
        centers = np.rint(centers).astype(int)
    onehot = _onehot(r, edges, centers)
    parts, normalized = [], {}
    for stat in statistics:
        moments, normalized[stat] = _statistic_curve(ds, stat, source, r, onehot, normalize)
        parts.append(moments)
    moments = xr.concat(parts, "statistic", join="outer", fill_value=0.0).compute()
    curves = _curves_from_moments(moments, statistics)
    curves.attrs = {
        "metric": metric.value,
        "source": source.value,
        "normalized_statistics": [s for s in statistics if normalized[s]],
    }
    fits = _fit_curves(curves, offset, confidence)
    out = xr.merge([curves, fits], combine_attrs="override")
    if bootstrap > 0:
        lo, hi = _bootstrap(
            ds, statistics, source, r, edges, normalize, offset, bootstrap, seed, confidence
        )
        out["decay_length_ci_low"] = lo.assign_coords(statistic=statistics)
        out["decay_length_ci_high"] = hi.assign_coords(statistic=statistics)
    out.attrs.update(
        ci_method="bootstrap" if bootstrap > 0 else "fit covariance", confidence=confidence
    )
    return _annotate(out, metric, ds)


def _curves_from_moments(moments: xr.Dataset, statistics: list[str]) -> xr.Dataset:
    mean, stderr = mean_and_stderr(moments)
    n = moments["n_points"]
    if "sum_err" in moments:
        single = moments["sum_err"].where(n == 1)
        stderr = stderr.fillna(single)
    rmean = moments["sum_r"] / n.where(n > 0)
    lead = [d for d in ("statistic", "inertia", "tau0", "n_sources") if d in mean.dims]
    curves = xr.Dataset(
        {
            "value": mean.transpose(*lead, "distance"),
            "stderr": stderr.transpose(*lead, "distance"),
            "n_points": n.transpose(*lead, "distance").astype(int),
            "distance_mean": rmean.transpose(*lead, "distance"),
        }
    )
    return curves.assign_coords(statistic=statistics)


def _annotate(out: xr.Dataset, metric: Metric, ds: xr.Dataset) -> xr.Dataset:
    if metric is Metric.HOPS:
        units, long_name = "1", "hop distance to the nearest source"
    else:
        units = ds["resistance_distance"].attrs.get("units", "1")  # pu impedance
        long_name = "resistance distance to the nearest source"
    for name in (
        "distance",
        "distance_mean",
        "decay_length",
        "decay_length_stderr",
        "decay_length_ci_low",
        "decay_length_ci_high",
    ):
        out[name].attrs.update(units=units)
    out["distance"].attrs["long_name"] = long_name
    out["value"].attrs.update(
        long_name="mean |standardized cumulant| (normalized by |a_p| where known)", units="1"
    )
    out["decay_length"].attrs["long_name"] = "decay length ℓ of A exp(-r/ℓ) + c"
    for name in ("inertia", "tau0", "n_sources"):
        if name in ds.coords and name in out.coords:
            out[name].attrs = dict(ds[name].attrs)
    return out
