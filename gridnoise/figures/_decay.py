"""Distance decay: per-node |skewness| and |kurtosis| against hops, with fitted decays."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._common import (
    LEGEND_FONTSIZE,
    STATISTIC_NAMES,
    fmt,
    hop_summary,
    hop_ticks,
    outside_legend,
    tau_colours,
    tau_label,
)

__all__ = ["decay_length_text", "distance_decay_figure"]


def _node_values(ds, stat, inertia, m, scale, theory=False):
    name = f"theory_{stat}" if theory else stat
    order = ("tau0", "placement", "node")
    x = abs(ds[name].sel(inertia=inertia, n_sources=m)).transpose(*order)
    err = None
    if not theory and f"{stat}_stderr" in ds:
        err = ds[f"{stat}_stderr"].sel(inertia=inertia, n_sources=m).transpose(*order)
    x, err = (x / scale, None if err is None else err / scale) if scale is not None else (x, err)
    return x.compute(), None if err is None else err.compute()


def distance_decay_figure(ds, dd_sim, dd_theory, inertia, m, scales, has_sim) -> Figure:
    """Per-node |skewness| and |kurtosis| against hops for each τ0 at ``M = m``.

    Parameters
    ----------
    ds : xarray.Dataset
        A noise store of the dataset contract (layout coordinates as variables).
    dd_sim, dd_theory : xarray.Dataset or None
        :func:`gridnoise.analysis.distance_decay` of the simulation (None: none) and of
        the theory, by hops; their fitted decays are drawn.
    inertia : str
        The inertia label drawn.
    m : int
        The number of sources drawn.
    scales : dict
        ``{statistic: |a_p|}`` dividing a statistic (the injected a3, a4), where known.
    has_sim : bool
        Whether the store holds simulated values (with error bars).

    Each panel's title states its fitted decay lengths with their 95 % intervals, or that
    they are not constrained (:func:`decay_length_text`).
    """
    stats = list(dd_theory.statistic.values)
    taus = dd_theory.tau0.values
    colours = tau_colours(taus)
    fig = Figure(figsize=(3.6 * len(taus) + 2.8, 3.0 * len(stats)), layout="constrained")
    axes = fig.subplots(len(stats), len(taus), squeeze=False)
    r = ds.distance.sel(n_sources=m).transpose("placement", "node").compute()
    rr = r.values.ravel()
    for i, stat in enumerate(stats):
        th, _ = _node_values(ds, stat, inertia, m, scales.get(stat), theory=True)
        sim, _err = (
            _node_values(ds, stat, inertia, m, scales.get(stat)) if has_sim else (None, None)
        )
        for j, tau in enumerate(taus):
            ax = axes[i, j]
            col = colours[float(tau)]
            _theory_band(ax, rr, th.sel(tau0=tau).values.ravel())
            if sim is not None:
                hop_summary(
                    ax,
                    rr,
                    sim.sel(tau0=tau).values.ravel(),
                    col,
                    label="simulation (nodes per hop)",
                )
            lengths = []
            for dd, color, style, label in (
                (dd_sim, col, "-", "simulation"),
                (dd_theory, "black", "--", "theory"),
            ):
                if dd is not None:
                    c = dd.sel(statistic=stat, inertia=inertia, tau0=tau, n_sources=m)
                    _fit(ax, c, color, style, label)
                    lengths.append(f"{label}: {decay_length_text(c)}")
            ax.set_title("\n".join([tau_label(tau), *lengths]), fontsize=LEGEND_FONTSIZE)
            norm = f" / $|a_{3 if stat == 'skewness' else 4}|$" if stat in scales else ""
            ax.set_xlabel("hops to the nearest source")
            hop_ticks(ax.xaxis)
            ax.set_ylabel(f"|{STATISTIC_NAMES[stat]}|{norm}")
            if j == len(taus) - 1:
                outside_legend(ax)
    fig.suptitle(f"Distance decay, $M$ = {m}, inertia {inertia}")
    return fig


def _theory_band(ax, hops, values) -> None:
    """The theory per hop: median line and 5–95 % band over the nodes."""
    ok = np.isfinite(values) & (hops >= 0)
    levels = np.unique(hops[ok])
    if levels.size == 0:
        return
    q = np.array([np.percentile(values[ok & (hops == h)], [5, 50, 95]) for h in levels])
    ax.fill_between(levels, q[:, 0], q[:, 2], color="0.8", lw=0, label="theory, 5–95 % of nodes")
    ax.plot(levels, q[:, 1], "-", color="0.35", lw=1.2, label="theory, median per hop")


def _fit(ax, c, color, style, label) -> None:
    """The fitted decay A exp(−r/ℓ) + c over the hops."""
    if not (np.isfinite(float(c.amplitude)) and np.isfinite(c.distance_mean).any()):
        return
    fit_r = np.linspace(0, float(np.nanmax(c.distance_mean)), 100)
    ell = float(c.decay_length)
    k = 0.0 if not np.isfinite(ell) or ell == 0 else 1.0 / ell
    ax.plot(
        fit_r,
        float(c.amplitude) * np.exp(-k * fit_r) + float(c.offset),
        style,
        color=color,
        lw=1.6,
        label=f"{label} fit A exp(−r/ℓ) + c",
    )


def decay_length_text(c) -> str:
    """``ℓ = 14.8 hops [12.0, 19.1]`` (95 % interval), or ``ℓ not constrained``.

    A decay length whose value or interval is not finite (a flat fit, ℓ = ∞) is not
    constrained by the data: the rule of :func:`gridnoise.marks.fit_flag`, the report's
    table's flag (not imported: the marks format their tables with this package).
    """
    ell, lo, hi = (
        float(c[n]) for n in ("decay_length", "decay_length_ci_low", "decay_length_ci_high")
    )
    if not np.all(np.isfinite([ell, lo, hi])):
        return "ℓ not constrained"
    return f"ℓ = {fmt(ell, 3)} hops [{fmt(lo, 3)}, {fmt(hi, 3)}]"
