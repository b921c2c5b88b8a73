"""Theory against simulation per node (the paper's Fig. S1)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._common import STATISTIC_NAMES, fmt

__all__ = ["theory_vs_simulation_figure"]


def theory_vs_simulation_figure(ds, m) -> Figure:
    """Simulated against theoretical variance, skewness and kurtosis per node at ``M = m``.

    Like the paper's Fig. S1: one marker per inertia, one colour per τ0, the diagonal
    ``simulation = theory``; ``ds`` is a store with simulated values.
    """
    stats = [s for s in ("variance", "skewness", "kurtosis") if s in ds and f"theory_{s}" in ds]
    fig = Figure(figsize=(4.0 * len(stats), 3.8), layout="constrained")
    axes = fig.subplots(1, len(stats), squeeze=False)[0]
    markers = "os^vD"
    for ax, stat in zip(axes, stats, strict=True):
        sub = ds[[stat, f"theory_{stat}"] + ([f"{stat}_stderr"] if f"{stat}_stderr" in ds else [])]
        sub = sub.sel(n_sources=m).compute()
        for k, inertia in enumerate(sub.inertia.values):
            for c, tau in enumerate(sub.tau0.values):
                s = sub.sel(inertia=inertia, tau0=tau)
                x, y = s[f"theory_{stat}"].values.ravel(), s[stat].values.ravel()
                yerr = (
                    s[f"{stat}_stderr"].values.ravel()
                    if f"{stat}_stderr" in s and x.size <= 2000
                    else None
                )
                ax.errorbar(
                    x,
                    y,
                    yerr=yerr,
                    fmt=markers[k % len(markers)],
                    ms=3,
                    alpha=0.6,
                    color=f"C{c}",
                    label=f"{inertia}, τ0 = {fmt(tau)} s",
                )
        both = np.concatenate([sub[f"theory_{stat}"].values.ravel(), sub[stat].values.ravel()])
        both = both[np.isfinite(both)]
        if both.size:
            lo, hi = both.min(), both.max()
            ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="simulation = theory")
            if stat == "variance" and lo > 0:
                ax.set_xscale("log")
                ax.set_yscale("log")
        units = ds[stat].attrs.get("units", "1")
        ax.set_xlabel(f"theory {STATISTIC_NAMES[stat]} ({units})")
        ax.set_ylabel(f"simulated {STATISTIC_NAMES[stat]} ({units})")
        ax.legend(fontsize=6)
    fig.suptitle(f"Theory against simulation per node, M = {m}")
    return fig
