"""Paper Fig. 3: skewness and kurtosis node by node, one column per number of sources."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from ._common import draw_map, fmt, has_map, tau_colours

__all__ = ["node_panels"]

#: Nodes per panel that get error bars: those with the largest standard errors (as the
#: paper marks the nodes that fluctuate most when the simulation time is doubled).
ERROR_BAR_NODES = 5

_LABEL = {"skewness": "skewness κ3/κ2^1.5 (1)", "kurtosis": "excess kurtosis κ4/κ2² (1)"}


def _a(ds: xr.Dataset, stat: str, tau) -> str:
    from gridnoise.analysis import injected_cumulants

    a3, a4 = injected_cumulants(ds)
    a = a3 if stat == "skewness" else a4
    return fmt(a.sel(tau0=tau) if "tau0" in a.dims else a)


def node_panels(ds: xr.Dataset, inertia) -> Figure:
    """Per-node skewness and kurtosis (simulation ×, theory ○) for each M and τ0.

    Columns: numbers of sources M (placement 0); rows: a map with the sources (when the
    store holds one), skewness, kurtosis. Colours: τ0, long blue and short red.
    """
    ms = ds.n_sources.values
    taus = ds.tau0.values
    colours = tau_colours(taus)
    mapped = has_map(ds)
    rows = (["map"] if mapped else []) + ["skewness", "kurtosis"]
    fig = Figure(figsize=(4.2 * len(ms), 2.9 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), len(ms), squeeze=False)
    sim = "skewness" in ds and bool(ds.skewness.notnull().any())
    names = [
        v
        for v in (
            "skewness",
            "kurtosis",
            "skewness_stderr",
            "kurtosis_stderr",
            "theory_skewness",
            "theory_kurtosis",
            "is_source",
        )
        if v in ds
    ]
    sub = ds[names].sel(inertia=inertia).isel(placement=0).compute()
    index = np.arange(ds.sizes["node"])
    for c, m in enumerate(ms):
        s = sub.sel(n_sources=m)
        for r, row in enumerate(rows):
            ax = axes[r, c]
            if row == "map":
                draw_map(
                    ax, ds, highlight=np.flatnonzero(s.is_source.values), highlight_label="sources"
                )
                ax.set_title(f"M = {m} source{'' if m == 1 else 's'}")
                continue
            for tau in taus:
                col = colours[float(tau)]
                t = s.sel(tau0=tau)
                label = f"τ0 = {fmt(tau)} s (a{3 if row == 'skewness' else 4} = {_a(ds, row, tau)})"
                if sim:
                    y = t[row].values
                    ax.plot(index, y, "x", ms=2.5, mew=0.6, color=col, label=f"simulation, {label}")
                    err = t.get(f"{row}_stderr")
                    if err is not None and np.isfinite(err.values).any():
                        worst = np.argsort(np.nan_to_num(err.values, nan=-1.0))[-ERROR_BAR_NODES:]
                        ax.errorbar(
                            index[worst],
                            y[worst],
                            yerr=err.values[worst],
                            fmt="none",
                            ecolor="k",
                            elinewidth=0.8,
                            capsize=2,
                        )
                ax.plot(
                    index,
                    t[f"theory_{row}"].values,
                    "o",
                    ms=1.8,
                    mfc="none",
                    mew=0.4,
                    color=col,
                    alpha=0.8,
                    label=f"theory, {label}" if not sim else "theory",
                )
            ax.axhline(0.0, color="0.6", lw=0.5)
            ax.set_xlabel("node (case order)")
            ax.set_ylabel(_LABEL[row])
            if not mapped and r == 0:
                ax.set_title(f"M = {m} source{'' if m == 1 else 's'}")
            ax.legend(fontsize=5.5, loc="best")
    fig.suptitle(
        f"Angle skewness and kurtosis per node ({ds.attrs.get('grid', '')}; inertia: "
        f"{inertia}; black bars: the {ERROR_BAR_NODES} largest standard errors)"
    )
    return fig
