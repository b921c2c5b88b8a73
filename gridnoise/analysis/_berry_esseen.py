"""Berry–Esseen convergence: non-Gaussianity against the number of independent sources.

With M independent, identically distributed sources the standardized skewness of the
angles falls as M^(−1/2) and the excess kurtosis as M^(−1) once M is large (Sec. III E,
Eq. (eq_momentsM) of the reference paper; equations are cited by their LaTeX labels). On
a real grid the sources do not contribute equally, and the effective number of contributing
sources at node i is the participation number of the long-τ0 Green's function weights
(Eq. (eq_moments)):

    P_i = (Σ_s G1(s, i)²)² / Σ_s G1(s, i)⁴,

for which the long-τ0 limit gives exactly kurtosis_i = a4 / P_i and
skewness_i = a3 Σ_s G1³ / (Σ_s G1²)^(3/2). Over a modest range of M the slopes in M are
pre-asymptotic; against P the asymptotic −1 (kurtosis) and, on average, −1/2 (|skewness|)
apply. :func:`berry_esseen` measures both.

The value at each M describes the typical node: by default the median over the nodes of a
placement, averaged over placements. A mean over nodes is dominated by the few nodes near
a sign change of G1, where at finite τ0 the standardized cumulants grow without bound
(Sec. IV): on case300 with one source at τ0 = 1000 s one node has excess kurtosis ~2,000
against a4 = 6, the node mean is 38, and the mean gives a kurtosis slope of −0.80 where
the exact long-τ0 limit has −0.51 (mean) or −0.64 (median). ``average="mean"`` keeps the
plain mean.
"""

from __future__ import annotations

import enum
import logging
import warnings

import numpy as np
import xarray as xr

from ._common import (
    Source,
    binned_moments,
    choice,
    injected_cumulants,
    mean_and_stderr,
    node_class_mask,
    ols,
    reads_store,
    statistic_values,
)
from ._saturation import CORRELATION, common_factor, component_scale, saturation_fit

__all__ = ["berry_esseen", "participation_number"]

logger = logging.getLogger(__name__)

_STATISTICS = ("skewness", "kurtosis")
_REFERENCE = {"skewness": -0.5, "kurtosis": -1.0}
_SLOPE_NAMES = ("slope", "slope_stderr", "slope_ci_low", "slope_ci_high", "intercept")
#: Standard error of a sample median over that of the mean, for normal data (√(π/2)).
_MEDIAN_EFFICIENCY = float(np.sqrt(np.pi / 2))


class Average(enum.StrEnum):
    """How the nodes of a placement are summarized: their median or their mean."""

    MEDIAN = "median"
    MEAN = "mean"


@reads_store
def participation_number(ds: xr.Dataset, tau0: float | None = None) -> xr.DataArray:
    """Participation number P_i of the sources at each node, from the long-τ0 theory.

    If the dataset carries a ``participation_number`` variable (every sweep store since it
    was added: computed from the long-τ0 Green's functions, exact) it is returned.
    Otherwise P_i = a4 / theory_kurtosis_i at the largest τ0 of the store (or `tau0`): in the
    long-τ0 limit the excess kurtosis is a4 Σ_s G1⁴ / (Σ_s G1²)² = a4 / P_i (Eq.
    (eq_moments) summed over independent sources), so this is exact only where the largest
    τ0 is long compared with the grid's time scales.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract with ``theory_kurtosis``.
    tau0 : float, optional
        Correlation time (s) taken as the long-τ0 limit; default the largest in the store.

    Returns
    -------
    xarray.DataArray
        P_i (dimensionless, 1 ≤ P_i ≤ M) over (inertia, n_sources, placement, node); NaN
        where a4 is unknown or zero or the theory kurtosis is not positive·a4. Lazy when the
        input is.
    """
    if "participation_number" in ds:
        return ds["participation_number"]
    a4 = injected_cumulants(ds)[1]
    tau = float(ds.tau0.max()) if tau0 is None else float(ds.tau0.sel(tau0=tau0, method="nearest"))
    if "tau0" in a4.dims:
        a4 = a4.sel(tau0=tau, drop=True)
    kurt = ds["theory_kurtosis"].sel(tau0=tau, drop=True)
    p = (a4 / kurt).where(np.isfinite(a4) & (a4 != 0))
    p = p.where(p > 0)
    p.attrs = {"units": "1", "long_name": "participation number of the sources", "tau0": tau}
    return p.rename("participation_number")


def _mean_over(y: xr.DataArray, dims) -> tuple[xr.DataArray, xr.DataArray]:
    """Mean and its standard error over `dims` (sums: empty slices stay quiet)."""
    n = y.notnull().sum(dims)
    mean = y.sum(dims) / n.where(n > 0)
    var = ((y - mean) ** 2).sum(dims) / (n.where(n > 1) - 1)
    return mean, np.sqrt(var / n.where(n > 1))


def _per_m(x: xr.DataArray, statistic: str, average: Average) -> xr.Dataset:
    """|skewness| and excess kurtosis at each M, over (placement, node).

    ``mean``: the mean over all points, with its standard error. ``median``: the median
    over the nodes of each placement, then the mean over placements, whose spread gives
    the standard error (NaN with one placement).
    """
    y = abs(x) if statistic == "skewness" else x
    dims = [d for d in ("placement", "node") if d in y.dims]
    n_points = y.notnull().sum(dims)
    if average is Average.MEAN:
        mean, stderr = _mean_over(y, dims)
    else:
        if y.chunks is not None:
            y = y.chunk({"node": -1})
        typical = y.median("node")  # NaN for a job not done (All-NaN warning silenced)
        mean, stderr = _mean_over(typical, [d for d in dims if d != "node"])
    return xr.Dataset({"value": abs(mean), "stderr": stderr, "n_points": n_points})


def _per_participation(x, statistic, logp, onehot, edges, average: Average):
    dims = [d for d in ("n_sources", "placement", "node") if d in x.dims]
    y = abs(x) if statistic == "skewness" else x
    y = y.where(logp.notnull())
    if average is Average.MEDIAN:
        return _binned_medians(y, logp, edges, dims)
    moments = binned_moments(y, onehot, dims, {"logp": logp})
    mean, stderr = mean_and_stderr(moments)
    n = moments["n_points"]
    return xr.Dataset(
        {
            "participation_value": abs(mean),
            "participation_stderr": stderr,
            "participation_n_points": n,
            "participation": np.exp(moments["sum_logp"] / n.where(n > 0)),
        }
    )


def _binned_medians(y: xr.DataArray, logp: xr.DataArray, edges: np.ndarray, dims) -> xr.Dataset:
    """Median of `y` in each log-P bin, pooling `dims`; one leading slice in memory at once."""
    y, logp = xr.broadcast(y, logp)
    lead = [d for d in y.dims if d not in dims]
    y, logp = y.transpose(*lead, *dims), logp.transpose(*lead, *dims)
    n_bins = edges.size - 1
    shape = tuple(y.sizes[d] for d in lead)
    out = {k: np.full(shape + (n_bins,), np.nan) for k in ("value", "stderr", "n", "p")}
    for idx in np.ndindex(shape):
        sel = dict(zip(lead, idx, strict=True))
        yv = np.asarray(y.isel(sel).values, float).ravel()
        lv = np.asarray(logp.isel(sel).values, float).ravel()
        ok = np.isfinite(yv) & np.isfinite(lv)
        yv, lv = yv[ok], lv[ok]
        which = np.clip(np.searchsorted(edges, lv, side="right") - 1, 0, n_bins - 1)
        for b in range(n_bins):
            in_bin = which == b
            k = int(in_bin.sum())
            out["n"][idx + (b,)] = k
            if k == 0:
                continue
            out["value"][idx + (b,)] = abs(np.median(yv[in_bin]))
            out["p"][idx + (b,)] = np.exp(lv[in_bin].mean())
            if k > 1:
                sd = np.std(yv[in_bin], ddof=1)
                out["stderr"][idx + (b,)] = _MEDIAN_EFFICIENCY * sd / np.sqrt(k)
    dims_out = (*lead, "participation_bin")
    coords = {d: y[d] for d in lead}
    return xr.Dataset(
        {
            "participation_value": (dims_out, out["value"]),
            "participation_stderr": (dims_out, out["stderr"]),
            "participation_n_points": (dims_out, out["n"]),
            "participation": (dims_out, out["p"]),
        },
        coords=coords,
    )


def _slopes(x: xr.DataArray, y: xr.DataArray, along: str, confidence: float) -> xr.Dataset:
    """Log–log OLS slopes of y against x along one dimension, for every other index."""
    x, y = xr.broadcast(x, y)
    lead = [d for d in y.dims if d != along]
    xv = np.log(x.transpose(*lead, along).values)
    with np.errstate(divide="ignore", invalid="ignore"):
        yv = np.log(y.transpose(*lead, along).values)
    shape = yv.shape[:-1]
    res = {k: np.full(shape, np.nan) for k in _SLOPE_NAMES}
    for idx in np.ndindex(shape):
        fit = ols(xv[idx], yv[idx], confidence)
        for k in _SLOPE_NAMES:
            res[k][idx] = fit[k]
    return xr.Dataset({k: (lead, v) for k, v in res.items()}, coords={d: y[d] for d in lead})


@reads_store
def berry_esseen(
    ds: xr.Dataset,
    *,
    node_class: str | xr.DataArray = "all",
    average: str = "median",
    participation_tau0: float | None = None,
    participation_bins: int = 12,
    confidence: float = 0.95,
    small_m: int = 8,
) -> xr.Dataset:
    """|Skewness| and excess kurtosis against the number of sources M, with log–log slopes.

    For the simulation and the theory, each statistic is summarized over the nodes of
    `node_class` and the placements at every M: |skewness| (its sign changes across the
    grid, Sec. IV) and the excess kurtosis (absolute value of the summary), by default the
    median over the nodes of each placement averaged over placements (see the module
    docstring for why not the mean). The slopes of
    log(value) against log(M) (OLS; Student-t interval on the regression standard error)
    are compared with the Berry–Esseen rates −1/2 and −1. The same values are also binned
    (log-spaced) in the participation number P_i (:func:`participation_number`), pooling
    every M, and their slopes against log P fitted in the same way.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract, in memory or dask-backed.
    node_class : {"all", "source", "nonsource"} or xarray.DataArray
        Nodes entering the averages, or a boolean mask over (n_sources, placement, node).
    average : {"median", "mean"}
        Node summary: ``median`` (default; per placement, then the mean over placements,
        whose spread gives ``stderr``; in P bins the median of the pooled points) or
        ``mean`` (over all points, with its standard error).
    participation_tau0 : float, optional
        For a store without ``participation_number`` only: τ0 (s) whose theory gives P_i;
        default the largest in the store.
    participation_bins : int
        Number of log-spaced bins in P.
    confidence : float
        Confidence level of the slopes' intervals.
    small_m : int
        Largest M of the small-M log–log slope (``small_m_slope``).

    Returns
    -------
    xarray.Dataset
        Dimensions ``source`` (simulation, theory), ``statistic`` (skewness, kurtosis),
        ``inertia``, ``tau0``, ``n_sources`` and ``participation_bin``. Variables:
        ``value``, ``stderr``, ``n_points`` against M; ``slope``, ``slope_stderr``,
        ``slope_ci_low``, ``slope_ci_high``, ``intercept`` (log–log in M);
        ``participation`` (geometric mean P in a bin), ``participation_value``,
        ``participation_stderr``, ``participation_n_points``, and the slopes against P as
        ``participation_slope`` etc.; ``reference_slope`` (−1/2, −1). Computed
        (numpy-backed). Slopes are NaN with fewer than two usable points; their intervals
        with fewer than three.

        Under correlated sources (a ``correlation`` axis, ``sources: {correlation: ρ}``)
        every curve and fit is per ρ (the ρ = 0 numbers are those of a store without the
        axis), and: ``small_m_slope`` (with ``_ci_low``, ``_ci_high``), the log–log slope
        over M ≤ `small_m`; ``saturation`` (with ``_stderr``, ``_ci_low``, ``_ci_high``)
        and ``saturation_amplitude``, S and A of value ≈ A M^(−q) + S
        (:func:`~gridnoise.analysis.saturation_fit`, q = 1/2, 1); ``predicted_saturation``
        over M, the typical node's |standardized cumulant| of the common factor's
        response (:func:`~gridnoise.analysis.common_factor`; 0 at ρ = 0), the level the
        theory says the values tend to as the common factor takes over; ``common_floor``
        over M, the typical node's common part of the statistic (γ^C w^{p/2}: what is left
        once the independent sources have averaged out); and ``common_share`` w over M,
        the typical node's common share of the variance. Without
        ρ = 0 in the store the predicted level is the long-τ0 one, |ã_3| and ã_4
        (attribute ``saturation_origin``). The saturation fit is there for every store.
    """
    average = choice(Average, average, "average")
    mask = node_class_mask(ds, node_class)
    p = participation_number(ds, participation_tau0)
    if CORRELATION in p.dims:  # a4 / kurtosis is P at ρ = 0 only
        p = (
            p.sel({CORRELATION: 0.0})
            if bool((p[CORRELATION] == 0).any())
            else p.isel({CORRELATION: 0})
        )
        p = p.drop_vars(CORRELATION)
    if mask is not None:
        p = p.where(mask)
    onehot, logp, edges = _participation_bins(p, participation_bins)
    per_source = []
    with warnings.catch_warnings():  # medians of jobs not done: NaN, as intended
        warnings.filterwarnings("ignore", "All-NaN slice encountered", RuntimeWarning)
        for src in Source:
            per_stat = []
            for stat in _STATISTICS:
                x = _values_or_nan(ds, stat, src)
                if mask is not None:
                    x = x.where(mask)
                per_stat.append(
                    xr.merge(
                        [
                            _per_m(x, stat, average),
                            _per_participation(x, stat, logp, onehot, edges, average),
                        ]
                    )
                )
            per_source.append(xr.concat(per_stat, "statistic"))
        curves = (
            xr.concat(per_source, "source")
            .assign_coords(source=[s.value for s in Source], statistic=list(_STATISTICS))
            .compute()
        )
    curves = curves.assign_coords(n_sources=curves.n_sources.astype(float))
    in_m = _slopes(
        curves.n_sources.where(curves.n_sources > 0), curves["value"], "n_sources", confidence
    )
    in_p = _slopes(
        curves["participation"], curves["participation_value"], "participation_bin", confidence
    )
    out = xr.merge([curves, in_m, in_p.rename({k: f"participation_{k}" for k in _SLOPE_NAMES})])
    small = curves.n_sources.where((curves.n_sources > 0) & (curves.n_sources <= small_m))
    small_fit = _slopes(small, curves["value"].where(small.notnull()), "n_sources", confidence)
    out = xr.merge(
        [
            out,
            small_fit[["slope", "slope_ci_low", "slope_ci_high"]].rename(
                {k: f"small_m_{k}" for k in ("slope", "slope_ci_low", "slope_ci_high")}
            ),
            _saturation_fits(curves, confidence),
        ]
    )
    origin = None
    if CORRELATION in ds.dims:
        predicted, origin = _predicted_saturation(ds, mask, average)
        out = xr.merge([out, predicted])
    out = out.assign_coords(n_sources=ds.n_sources.values)
    out["reference_slope"] = ("statistic", [_REFERENCE[s] for s in _STATISTICS])
    out.attrs = {
        "node_class": node_class if isinstance(node_class, str) else "custom mask",
        "average": average.value,
        "participation_tau0": float(p.attrs.get("tau0", np.nan)),
        "confidence": confidence,
        "small_m": small_m,
    }
    if origin is not None:
        out.attrs["saturation_origin"] = origin
    for name in ("inertia", "tau0", "n_sources", CORRELATION):
        if name in ds.coords:
            out[name].attrs = dict(ds[name].attrs)
    out["participation"].attrs = {
        "units": "1",
        "long_name": "participation number (bin geometric mean)",
    }
    return out


def _values_or_nan(ds: xr.Dataset, statistic: str, source: Source) -> xr.DataArray:
    try:
        return statistic_values(ds, statistic, source)
    except KeyError:
        logger.info("no %s %s in the dataset; its curves are NaN", source.value, statistic)
        ref = ds["theory_" + statistic] if source is Source.SIMULATION else ds[statistic]
        return xr.full_like(ref, np.nan, dtype=float)


def _participation_bins(p: xr.DataArray, n_bins: int):
    logp = np.log(p.where(p > 0))
    lo, hi = (float(v) for v in xr.concat([logp.min(), logp.max()], "k").compute().values)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        lo, hi = 0.0, 1.0
    edges = np.linspace(lo, hi + 1e-9 * max(1.0, abs(hi)) + 1e-12, n_bins + 1)
    b = xr.DataArray(np.arange(n_bins), dims="participation_bin")
    lo_e = xr.DataArray(edges[:-1], dims="participation_bin", coords={"participation_bin": b})
    hi_e = xr.DataArray(edges[1:], dims="participation_bin", coords={"participation_bin": b})
    return (logp >= lo_e) & (logp < hi_e), logp, edges


_FIT_NAMES = ("saturation", "saturation_stderr", "saturation_ci_low", "saturation_ci_high")


def _saturation_fits(curves: xr.Dataset, confidence: float) -> xr.Dataset:
    """S and A of value ≈ A M^(−q) + S for every curve, unweighted (the stderr of a mean over
    a few placements is too noisy to weight by), so simulation and theory are fitted alike."""
    value = curves["value"].transpose(..., "n_sources")
    lead = value.dims[:-1]
    m = curves.n_sources.values.astype(float)
    res = {k: np.full(value.shape[:-1], np.nan) for k in (*_FIT_NAMES, "amplitude")}
    stat_axis = lead.index("statistic")
    for idx in np.ndindex(value.shape[:-1]):
        order = 3 if str(curves.statistic.values[idx[stat_axis]]) == "skewness" else 4
        fit = saturation_fit(m, value.values[idx], None, order, confidence)
        for k in res:
            res[k][idx] = fit[k]
    names = {**{k: k for k in _FIT_NAMES}, "amplitude": "saturation_amplitude"}
    return xr.Dataset(
        {names[k]: (lead, v) for k, v in res.items()}, coords={d: value[d] for d in lead}
    )


def _predicted_saturation(ds: xr.Dataset, mask, average: Average) -> tuple[xr.Dataset, str]:
    """Typical |γ_p^C| and common share at each M, per ρ (0 at ρ = 0), and their origin."""
    rho = ds[CORRELATION]
    try:
        common = common_factor(ds)
    except KeyError as err:
        logger.info("berry_esseen: %s; the predicted saturation is the long-τ0 level", err)
        a3, a4 = injected_cumulants(ds)
        levels = [abs(a3) / component_scale(3, rho), a4 / component_scale(4, rho)]
        level = xr.concat(levels, "statistic").assign_coords(statistic=list(_STATISTICS))
        level = level.where(rho > 0, 0.0)
        return xr.Dataset({"predicted_saturation": level}), "long-tau0"
    per_stat = []
    for stat in _STATISTICS:
        x = common[f"common_{stat}"]
        if mask is not None:
            x = x.where(mask)
        per_stat.append(_per_m(x, stat, average)["value"])
    level = xr.concat(per_stat, "statistic").assign_coords(statistic=list(_STATISTICS))
    per_stat = []
    for stat in _STATISTICS:
        x = common[f"common_part_{stat}"]
        per_stat.append(_per_m(x if mask is None else x.where(mask), stat, average)["value"])
    floor = xr.concat(per_stat, "statistic").assign_coords(statistic=list(_STATISTICS))
    share = common["common_share"]
    if mask is not None:
        share = share.where(mask)
    share = _per_m(share, "kurtosis", average)["value"]
    out = xr.Dataset({"predicted_saturation": level, "common_floor": floor, "common_share": share})
    out = out.reindex({CORRELATION: rho.values}, fill_value=0.0).compute()
    return out.assign_coords(n_sources=out.n_sources.astype(float)), "theory"
