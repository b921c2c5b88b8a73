"""Berry–Esseen convergence: log–log cumulants against M and the participation number."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._common import STATISTIC_NAMES, fmt, log_axes, outside_legend, tau_colours, tau_label

__all__ = ["berry_esseen_figure"]


def berry_esseen_figure(be, inertia) -> Figure:
    """Log–log |skewness| and excess kurtosis against M and against the participation number.

    Parameters
    ----------
    be : xarray.Dataset
        :func:`gridnoise.analysis.berry_esseen` of a store (all nodes).
    inertia : str
        The inertia label drawn; the −1/2 and −1 reference slopes are dotted.
    """
    fig = Figure(figsize=(12.0, 7.0), layout="constrained")
    colours = tau_colours(be.tau0.values)
    axes = fig.subplots(2, 2, squeeze=False)
    m = be.n_sources.values.astype(float)
    for j, stat in enumerate(be.statistic.values):
        ref = float(be.reference_slope.sel(statistic=stat))
        for row, (xname, yname, xlabel) in enumerate(
            (
                ("n_sources", "value", "number of sources $M$"),
                ("participation", "participation_value", "participation number $P$"),
            )
        ):
            ax = axes[row, j]
            prefix = "" if row == 0 else "participation_"
            for tau in be.tau0.values:
                for source, style in (("simulation", "o"), ("theory", "--")):
                    b = be.sel(source=source, statistic=stat, inertia=inertia, tau0=tau)
                    x = m if row == 0 else b[xname].values
                    y = b[yname].values
                    if not np.isfinite(y).any():
                        continue
                    slope = float(b[prefix + "slope"])
                    label = f"{source}, {tau_label(tau)}, slope {fmt(slope, 2)}"
                    if source == "simulation":
                        err = b["stderr" if row == 0 else "participation_stderr"].values
                        ax.errorbar(
                            x, y, yerr=err, fmt=style, ms=4, color=colours[float(tau)], label=label
                        )
                    else:
                        ax.plot(x, y, style, color=colours[float(tau)], label=label)
            xs = m if row == 0 else be[xname].sel(inertia=inertia).values.ravel()
            xs = xs[np.isfinite(xs) & (xs > 0)]
            if xs.size:
                x0, x1 = xs.min(), xs.max()
                y0 = np.nanmax(be[yname].sel(statistic=stat, inertia=inertia).values)
                if np.isfinite(y0) and y0 > 0:
                    ax.plot(
                        [x0, x1],
                        [y0, y0 * (x1 / x0) ** ref],
                        ":",
                        color="k",
                        label=f"slope {ref:g}",
                    )
            log_axes(ax, m if row == 0 else None)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(f"|{STATISTIC_NAMES[stat]}|")
            if j == len(be.statistic.values) - 1:
                outside_legend(ax)
    fig.suptitle(f"Berry–Esseen convergence, inertia: {inertia}")
    return fig
