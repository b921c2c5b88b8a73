"""Paper Fig. 1: the wave after an abrupt power loss, as RoCoF maps per time window."""

from __future__ import annotations

from functools import partial

import numpy as np
import xarray as xr
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from gridnoise.analysis import ols

from ._common import (
    draw_map,
    first_job,
    fmt,
    has_map,
    hop_summary,
    hop_ticks,
    inertia_colours,
    outside_legend,
    slug,
    table,
)

__all__ = ["HZ_PER_S", "arrival_figure", "disturbance_figures", "disturbance_recipes", "rocof_maps"]


def _bus_position(ds: xr.Dataset) -> int:
    return int(np.flatnonzero(ds.node.values == int(ds.attrs["disturbance_bus"]))[0])


#: Hz/s per rad/s²: the RoCoF in the field's unit, d f / d t = (d²θ/dt²) / 2π.
HZ_PER_S = 1.0 / (2.0 * np.pi)


def rocof_maps(ds: xr.Dataset, inertia) -> Figure:
    """One map per window, buses coloured by their largest |RoCoF| (Hz/s, log scale).

    The store holds the RoCoF as d²θ/dt² (rad/s², ``max_rocof``); the maps show it as the
    rate of change of frequency in Hz/s, (d²θ/dt²)/2π (:data:`HZ_PER_S`).
    """
    sub = ds.sel(inertia=inertia)
    rocof = sub.max_rocof.values * HZ_PER_S  # (window, node), Hz/s
    windows = ds.window.values
    width = float(ds.attrs.get("window", windows[1] - windows[0] if len(windows) > 1 else 1.0))
    positive = rocof[np.isfinite(rocof) & (rocof > 0)]
    hi = positive.max() if positive.size else 1.0
    norm = LogNorm(vmin=max(hi * 1e-4, positive.min() if positive.size else hi * 1e-4), vmax=hi)
    fig = Figure(figsize=(3.0 * len(windows) + 0.8, 3.4), layout="constrained")
    axes = fig.subplots(1, len(windows), squeeze=False)[0]
    bus = _bus_position(ds)
    sc = None
    for ax, w, values in zip(axes, windows, rocof, strict=True):
        shown = np.where(values > 0, values, np.nan)
        sc = draw_map(
            ax,
            ds,
            np.clip(shown, norm.vmin, None),
            cmap="inferno",
            norm=norm,
            highlight=bus,
            highlight_label="disturbed bus",
        )
        ax.set_title(f"{fmt(w)}–{fmt(w + width)} s")
    if sc is not None:
        fig.colorbar(
            sc, ax=list(axes), shrink=0.85, label=r"max |RoCoF| = max $|\ddot\theta|/2\pi$ (Hz/s)"
        )
    axes[0].legend(fontsize=9, loc="lower left")
    fig.suptitle(
        f"{fmt(ds.attrs['delta_p_mw'])} MW lost at bus {ds.attrs['disturbance_bus']} "
        f"(t = {fmt(ds.attrs.get('disturbance_at', 0.0))} s) on {ds.attrs.get('grid', '')}; "
        f"inertia: {inertia}"
    )
    return fig


def arrival_figure(ds: xr.Dataset) -> Figure:
    """Arrival time of the wave against hops from the disturbed bus, per inertia profile."""
    hops = first_job(ds.distance).values
    fig = Figure(figsize=(7.5, 4.0), layout="constrained")
    ax = fig.subplots()
    colours = inertia_colours(ds.inertia.values)
    n = len(ds.inertia.values)
    for k, inertia in enumerate(ds.inertia.values):
        t = ds.arrival_time.sel(inertia=inertia).values
        col = colours[str(inertia)]
        offset = (k - (n - 1) / 2) * 0.7 / max(n, 1)
        hop_summary(
            ax,
            hops,
            t,
            col,
            offset=offset,
            width=0.6 / max(n, 1),
            label=f"{inertia}, nodes per hop",
        )
        levels = np.unique(hops)
        mean = [
            np.nanmean(t[hops == h]) if np.isfinite(t[hops == h]).any() else np.nan for h in levels
        ]
        ax.plot(levels + offset, mean, "-", lw=1.2, color=col, label=f"{inertia}, mean per hop")
    ax.set_xlabel("hops from the disturbed bus")
    hop_ticks(ax.xaxis)
    ax.set_ylabel("arrival time after the step (s)")
    frac = ds.attrs.get("arrival_fraction", 0.1)
    ax.set_title(f"Arrival: |RoCoF| first reaches {fmt(frac)} of the node's maximum")
    outside_legend(ax)
    return fig


def _nanmax(a) -> float:
    a = np.asarray(a, float)
    return float(np.max(a[np.isfinite(a)])) if np.isfinite(a).any() else np.nan


def _summary(ds: xr.Dataset) -> list[str]:
    bus = _bus_position(ds)
    rows = []
    hops = first_job(ds.distance).values
    for inertia in ds.inertia.values:
        sub = ds.sel(inertia=inertia)
        t = sub.arrival_time.values
        fit = ols(hops[hops > 0], t[hops > 0])
        speed = 1.0 / fit["slope"] if np.isfinite(fit["slope"]) and fit["slope"] > 0 else np.nan
        rows.append(
            [
                str(inertia),
                fmt(sub.rocof_at_step.values[bus] * HZ_PER_S),
                fmt(_nanmax(sub.max_rocof.values) * HZ_PER_S),
                fmt(_nanmax(sub.max_frequency_deviation.values)),
                fmt(_nanmax(t)),
                f"{np.isfinite(t).sum()} of {t.size}",
                fmt(speed),
            ]
        )
    head = [
        "inertia",
        "RoCoF at the bus at t = at⁺ (Hz/s)",
        "largest RoCoF magnitude (Hz/s)",
        "largest frequency deviation (Hz)",
        "latest arrival (s)",
        "nodes reached",
        "front speed (hops/s)",
    ]
    dp = float(ds.attrs["delta_p_pu"])
    return (
        [
            "## Disturbance",
            "",
            f"{fmt(ds.attrs['delta_p_mw'])} MW = {fmt(dp)} pu (base {fmt(ds.attrs['base_mva'])} MVA) "
            f"lost at bus {ds.attrs['disturbance_bus']} at t = {fmt(ds.attrs.get('disturbance_at', 0))} s. "
            "Newton's law at the first instant: RoCoF = −ΔP/(2π m) at an inertial disturbed bus "
            "(RoCoF in Hz/s, (d²θ/dt²)/2π).",
            "",
        ]
        + table(head, rows)
        + [""]
    )


def disturbance_recipes(ds: xr.Dataset) -> dict[str, partial]:
    """``{file name: thunk}`` of a disturbance store's figures (each a ``partial``)."""
    thunks = {}
    if has_map(ds):
        for inertia in ds.inertia.values:
            thunks[f"rocof_maps_{slug(inertia)}.png"] = partial(rocof_maps, ds, inertia)
    thunks["arrival_time.png"] = partial(arrival_figure, ds)
    return thunks


def disturbance_figures(ds: xr.Dataset) -> tuple[dict, list[str]]:
    """``({file name: Figure}, summary lines)`` of a disturbance store."""
    figures = {name: thunk() for name, thunk in disturbance_recipes(ds).items()}
    return figures, _summary(ds)
