"""Figures of the frequency and line-flow observables (issue 12).

- :func:`flow_map_figure` — the grid's lines coloured by flow skewness and excess kurtosis
  (needs the map variables of ``report: {map: true}``);
- :func:`frequency_exceedance_figure` — the fraction of time with |δf| above the threshold
  against τ0, one curve per M, simulated (points with error bars) and theory (lines).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

from ._common import TAU0, first_job, has_map, map_of, outside_legend, tau_colours

__all__ = ["flow_map_figure", "frequency_exceedance_figure"]


def _segments(ds: xr.Dataset) -> np.ndarray:
    xy, _branches = map_of(ds)
    x, y = xy[:, 0], xy[:, 1]
    position = {int(b): k for k, b in enumerate(np.asarray(ds["node"].values))}
    ends = np.array(
        [
            [position[int(a)], position[int(b)]]
            for a, b in zip(ds["from_bus"].values, ds["to_bus"].values, strict=True)
        ]
    )
    return np.stack(
        [
            np.stack([x[ends[:, 0]], y[ends[:, 0]]], -1),
            np.stack([x[ends[:, 1]], y[ends[:, 1]]], -1),
        ],
        axis=1,
    )


def flow_map_figure(ds: xr.Dataset, inertia, tau0=None, n_sources=None) -> Figure:
    """Lines coloured by the simulated flow skewness and excess kurtosis of one job.

    Parameters
    ----------
    ds : xarray.Dataset
        A store with ``flow_skewness``, ``flow_kurtosis`` and the map variables.
    inertia : str
        Inertia label.
    tau0, n_sources : float, int, optional
        The job (default: the largest τ0 and the smallest M; placement 0).
    """
    if not has_map(ds) or "flow_skewness" not in ds:
        raise ValueError("flow map needs flow_* and the map (report: {map: true})")
    tau0 = float(ds.tau0.max()) if tau0 is None else tau0
    n_sources = int(ds.n_sources.min()) if n_sources is None else n_sources
    job = dict(inertia=inertia, tau0=tau0, n_sources=n_sources)
    seg = _segments(ds)
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, stat, cmap in zip(axes, ("skewness", "kurtosis"), ("RdBu_r", "PuOr_r"), strict=True):
        values = ds[f"flow_{stat}"].sel(job).isel(placement=0).values
        finite = values[np.isfinite(values)]
        span = float(np.max(np.abs(finite))) if finite.size else 1.0
        lines = LineCollection(
            seg,
            array=values,
            cmap=cmap,
            linewidths=1.2,
            norm=TwoSlopeNorm(0.0, -span or -1.0, span or 1.0),
        )
        ax.add_collection(lines)
        ax.autoscale()
        ax.set_aspect("equal")
        ax.set_axis_off()
        src = (
            first_job(ds.is_source.sel(n_sources=n_sources)).values.astype(bool)
            if "is_source" in ds
            else None
        )
        if src is not None:
            xy, _branches = map_of(ds)
            ax.plot(xy[src, 0], xy[src, 1], "k*", ms=9, label="source")
            ax.legend(loc="lower right", fontsize=9)
        label = "skewness" if stat == "skewness" else "excess kurtosis"
        fig.colorbar(lines, ax=ax, shrink=0.8, label=f"flow {label}")
        ax.set_title(f"flow {label}\n{inertia}, {TAU0} = {tau0:g} s, $M$ = {n_sources}")
    return fig


def frequency_exceedance_figure(ds: xr.Dataset, inertia) -> Figure:
    """Fraction of time with |δf| > threshold against τ0, per M: simulated and theory.

    The fraction is averaged over nodes and placements (simulated: points with the mean
    standard error; theory ``theory_frequency_exceedance``: lines).
    """
    if "frequency_exceedance" not in ds and "theory_frequency_exceedance" not in ds:
        raise ValueError("frequency exceedance figure needs frequency_* variables")
    threshold = ds.attrs.get("frequency_threshold")
    sub = ds.sel(inertia=inertia)
    taus = np.asarray(sub.tau0.values, dtype=float)
    fig = Figure(figsize=(8.0, 4.4), layout="constrained")
    ax = fig.subplots()
    colours = tau_colours(sub.n_sources.values)
    for m in sub.n_sources.values:
        one = sub.sel(n_sources=m)
        colour = colours[m]
        if "theory_frequency_exceedance" in one:
            th = one.theory_frequency_exceedance.mean(["node", "placement"]).values
            ax.plot(taus, th, "-", color=colour, label=f"$M$ = {int(m)}, theory")
        if "frequency_exceedance" in one:
            ok = one.done if "done" in one else True
            sim = one.frequency_exceedance.where(ok)
            err = one.frequency_exceedance_stderr.where(ok)
            ax.errorbar(
                taus,
                sim.mean(["node", "placement"]).values,
                yerr=err.mean(["node", "placement"]).values,
                fmt="o",
                color=colour,
                capsize=3,
                label=f"$M$ = {int(m)}, simulation",
            )
    ax.set_xscale("log")
    ax.set_xlabel(f"{TAU0} (s)")
    unit = f"{threshold:g} Hz" if threshold is not None else "the threshold"
    ax.set_ylabel(f"fraction of time with $|\\delta f|$ > {unit}")
    ax.set_title(f"frequency exceedance, mean over nodes\n{inertia}")
    outside_legend(ax)
    return fig
