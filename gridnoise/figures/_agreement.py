"""Theory against simulation per node (the paper's Fig. S1)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._common import (
    STATISTIC_NAMES,
    outside_legend,
    tau_colours,
    tau_label,
    with_unit,
)

__all__ = ["theory_vs_simulation_figure"]


def theory_vs_simulation_figure(ds, m) -> Figure:
    """Simulated against theoretical variance, skewness and kurtosis per node at ``M = m``.

    Like the paper's Fig. S1: one row per inertia profile, one colour per τ0
    (:func:`tau_colours`), every node's error bar, the diagonal ``simulation = theory``;
    ``ds`` is a store with simulated values.
    """
    stats = [s for s in ("variance", "skewness", "kurtosis") if s in ds and f"theory_{s}" in ds]
    inertias = ds.inertia.values
    fig = Figure(figsize=(3.6 * len(stats) + 3.0, 3.4 * len(inertias) + 0.4), layout="constrained")
    axes = fig.subplots(len(inertias), len(stats), squeeze=False)
    colours = tau_colours(ds.tau0.values)
    for col, stat in enumerate(stats):
        sub = ds[[stat, f"theory_{stat}"] + ([f"{stat}_stderr"] if f"{stat}_stderr" in ds else [])]
        sub = sub.sel(n_sources=m).compute()
        units = ds[stat].attrs.get("units", "1")
        for row, inertia in enumerate(inertias):
            ax = axes[row, col]
            s = sub.sel(inertia=inertia)
            for tau in s.tau0.values:
                t = s.sel(tau0=tau)
                ax.errorbar(
                    t[f"theory_{stat}"].values.ravel(),
                    t[stat].values.ravel(),
                    yerr=t[f"{stat}_stderr"].values.ravel() if f"{stat}_stderr" in t else None,
                    fmt="o",
                    ms=3,
                    mew=0,
                    elinewidth=0.5,
                    alpha=0.6,
                    color=colours[float(tau)],
                    label=f"simulation, {tau_label(tau)}",
                )
            _diagonal(ax, s, stat)
            ax.set_xlabel(with_unit(f"theory {STATISTIC_NAMES[stat]}", units))
            ax.set_ylabel(with_unit(f"simulated {STATISTIC_NAMES[stat]}", units))
            ax.set_title(f"inertia {inertia}" if len(inertias) > 1 else STATISTIC_NAMES[stat])
        outside_legend(axes[0, -1])
    fig.suptitle(f"Theory against simulation per node, $M$ = {m}")
    return fig


def _diagonal(ax, s, stat: str) -> None:
    both = np.concatenate([s[f"theory_{stat}"].values.ravel(), s[stat].values.ravel()])
    both = both[np.isfinite(both)]
    if both.size:
        lo, hi = both.min(), both.max()
        ax.plot([lo, hi], [lo, hi], "k-", lw=1.0, label="simulation = theory", zorder=5)
        if stat == "variance" and lo > 0:
            ax.set_xscale("log")
            ax.set_yscale("log")
