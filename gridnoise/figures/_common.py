"""Helpers shared by the paper-figure reproductions: formatting, maps, job selection."""

from __future__ import annotations

import re

import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.ticker import FuncFormatter, Locator, LogLocator, MaxNLocator, NullFormatter

from gridnoise.contract import JOB_DIMS, MAP_VARIABLES

__all__ = [
    "FIGURE_STYLE",
    "INERTIA_PALETTE",
    "JOB_DIMS",
    "LEGEND_FONTSIZE",
    "STATISTIC_LABELS",
    "TAU0",
    "PlainLogLocator",
    "hop_summary",
    "hop_ticks",
    "inertia_colours",
    "outside_legend",
    "tau_label",
    "with_unit",
    "STATISTIC_NAMES",
    "fmt",
    "slug",
    "first_job",
    "has_map",
    "map_of",
    "draw_map",
    "log_axes",
    "tau_colours",
    "table",
]

#: How axis labels name the statistics of the dataset contract.
STATISTIC_NAMES = {"skewness": "skewness", "kurtosis": "excess kurtosis", "variance": "variance"}
#: Axis labels of the standardized statistics, symbols typeset (dimensionless: no unit).
STATISTIC_LABELS = {
    "skewness": r"skewness $\kappa_3/\kappa_2^{3/2}$",
    "kurtosis": r"excess kurtosis $\kappa_4/\kappa_2^{2}$",
    "variance": r"variance $\kappa_2$ (rad$^2$)",
}
#: The noise correlation time as typeset in labels.
TAU0 = r"$\tau_0$"
#: Smallest legend text (points): legends stay readable at a paper's column width.
LEGEND_FONTSIZE = 9
#: matplotlib rc settings of every report figure (``gridnoise report`` draws inside them).
FIGURE_STYLE = {
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": LEGEND_FONTSIZE,
    "legend.framealpha": 0.9,
    "lines.linewidth": 1.4,
    "errorbar.capsize": 2,
    "mathtext.fontset": "dejavusans",
    "pdf.fonttype": 42,  # TrueType in PDF: text stays text
    "svg.fonttype": "none",
}
#: One colour per inertia profile, in store order (disjoint from the τ0 colours).
INERTIA_PALETTE = ("tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink")
#: One colour per τ0, longest first (paper Fig. 3: long τ0 blue, short τ0 red).
TAU_PALETTE = ("tab:blue", "tab:red", "tab:orange", "tab:grey", "black")


def fmt(x, digits: int = 3) -> str:
    """A number for a label or a table cell (``—`` for NaN)."""
    x = float(x)
    if not np.isfinite(x):
        return "—" if np.isnan(x) else ("∞" if x > 0 else "−∞")
    return f"{x:.{digits}g}"


def slug(label) -> str:
    """A file-name-safe form of an axis label."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(label)).strip("_") or "x"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    """Markdown table lines."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def first_job(da: xr.DataArray) -> xr.DataArray:
    """The first entry along every job dimension the variable has (layout variables)."""
    return da.isel({d: 0 for d in JOB_DIMS if d in da.dims})


def has_map(ds: xr.Dataset) -> bool:
    return all(v in ds for v in MAP_VARIABLES)


def map_of(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """``(xy (N, 2), segments (E, 2, 2))`` of a store holding the map variables."""
    x = first_job(ds.bus_x).values
    y = first_job(ds.bus_y).values
    i = first_job(ds.branch_from).values.astype(int)
    j = first_job(ds.branch_to).values.astype(int)
    xy = np.column_stack([x, y])
    return xy, np.stack([xy[i], xy[j]], axis=1)


def draw_map(
    ax,
    ds: xr.Dataset,
    values=None,
    *,
    cmap="viridis",
    norm=None,
    size=4.0,
    highlight=None,
    highlight_label=None,
):
    """Branches in grey, buses coloured by ``values`` (N,); returns the scatter artist.

    ``highlight`` (node positions) are circled in pink, like the paper's marked source.
    """
    xy, seg = map_of(ds)
    ax.add_collection(LineCollection(seg, colors="0.75", linewidths=0.3, zorder=1))
    if values is None:
        sc = ax.scatter(xy[:, 0], xy[:, 1], s=size * 0.5, c="0.4", lw=0, zorder=2)
    else:
        order = np.argsort(np.nan_to_num(np.asarray(values, float), nan=-np.inf))
        sc = ax.scatter(
            xy[order, 0],
            xy[order, 1],
            s=size,
            c=np.asarray(values)[order],
            cmap=cmap,
            norm=norm,
            lw=0,
            zorder=2,
        )
    if highlight is not None:
        h = np.atleast_1d(highlight)
        ax.scatter(
            xy[h, 0],
            xy[h, 1],
            s=60,
            facecolors="none",
            edgecolors="deeppink",
            linewidths=1.5,
            zorder=3,
            label=highlight_label,
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xticks([])
    ax.set_yticks([])
    return sc


def tau_colours(taus) -> dict:
    """``{τ0: colour}``: longest blue, next red (paper Fig. 3), then :data:`TAU_PALETTE`."""
    order = sorted((float(t) for t in taus), reverse=True)
    return {t: TAU_PALETTE[k % len(TAU_PALETTE)] for k, t in enumerate(order)}


def inertia_colours(labels) -> dict:
    """``{inertia label: colour}`` in the order given (the store's), :data:`INERTIA_PALETTE`."""
    return {str(x): INERTIA_PALETTE[k % len(INERTIA_PALETTE)] for k, x in enumerate(labels)}


#: UDUNITS spellings of the contract (``units`` attributes) as axis labels show them.
_UNIT_TEXT = {"rad2": "rad$^2$", "rad s-2": "rad/s$^2$", "Hz2": "Hz$^2$", "pu2": "pu$^2$"}


def with_unit(name: str, units: str | None) -> str:
    """``name (unit)`` with the unit typeset; dimensionless (``1``) or None: the name alone."""
    if units in (None, "", "1"):
        return name
    return f"{name} ({_UNIT_TEXT.get(units, units)})"


def tau_label(tau) -> str:
    """``τ₀ = 0.2 s`` typeset."""
    return f"{TAU0} = {fmt(tau)} s"


def outside_legend(ax, **kwargs):
    """The axes' legend to its right, outside the data (None when nothing is labelled)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    opts = dict(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    opts.update(kwargs)
    return ax.legend(
        handles, labels, fontsize=max(LEGEND_FONTSIZE, opts.pop("fontsize", 0)), **opts
    )


def hop_summary(ax, hops, values, colour, *, label=None, offset=0.0, width=0.35):
    """Box plots of ``values`` per integer hop count (whiskers: 5–95 %), no outlier dots.

    Replaces per-node points stacked in vertical bars at integer hops. ``offset`` (hops)
    shifts the boxes so that two series at the same hops sit side by side.
    """
    hops = np.asarray(hops)
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values) & (hops >= 0)
    levels = np.unique(hops[ok])
    data = [values[ok & (hops == h)] for h in levels]
    if not data:
        return None
    art = ax.boxplot(
        data,
        positions=levels + offset,
        widths=width,
        whis=(5, 95),
        showfliers=False,
        patch_artist=True,
        manage_ticks=False,
        boxprops=dict(facecolor=colour, alpha=0.35, edgecolor=colour),
        medianprops=dict(color=colour, lw=1.5),
        whiskerprops=dict(color=colour),
        capprops=dict(color=colour),
    )
    if label is not None:
        art["boxes"][0].set_label(label)
    return art


class PlainLogLocator(Locator):
    """Log-axis ticks at 1, 2, 5 × 10^k, thinned to 1, 3 × 10^k, then 10^k, to fit.

    The first set of :data:`SUBS` whose ticks inside the view fit the axis' tick space
    (:meth:`matplotlib.axis.Axis.get_tick_space`, from its length and label size) is
    used, so a short axis spanning several decades gets no overlapping labels; with
    decades alone still too many, every n-th decade (:class:`matplotlib.ticker.LogLocator`).
    A view narrower than 1-2-5 can label twice gets ticks at every mantissa 1…9 that fit.
    """

    #: Mantissas of the ticks, densest first.
    SUBS = ((1.0, 2.0, 5.0), (1.0, 3.0), (1.0,))

    def __call__(self):
        vmin, vmax = self.axis.get_view_interval()
        return self.tick_values(vmin, vmax)

    def tick_values(self, vmin, vmax):
        space = max(int(self.axis.get_tick_space()), 2) if self.axis is not None else 9
        lo, hi = sorted((float(vmin), float(vmax)))
        if lo <= 0.0 and self.axis is not None:
            lo = float(self.axis.get_minpos())
        if not (0.0 < lo < np.inf and hi < np.inf):
            return np.array([])
        decades = 10.0 ** np.arange(np.floor(np.log10(lo)) - 1, np.ceil(np.log10(hi)) + 2)

        def at(subs):
            ticks = np.sort(np.outer(decades, subs).ravel())
            return ticks, np.count_nonzero((ticks >= lo) & (ticks <= hi))

        ticks, n = at(self.SUBS[0])
        if n < 2:  # less than a decade: every mantissa, where they fit
            dense, n_dense = at(np.arange(1.0, 10.0))
            return dense if n_dense <= space else ticks
        for subs in self.SUBS:
            ticks, n = at(subs)
            if n <= space:
                return ticks
        decade_ticks = LogLocator(subs=(1.0,), numticks=space)
        decade_ticks.set_axis(self.axis)
        return decade_ticks.tick_values(lo, hi)


def log_axes(ax, xticks=None) -> None:
    """Log–log axes labelled with plain numbers (:class:`PlainLogLocator`, or at `xticks`)."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(PlainLogLocator())
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(NullFormatter())
    if xticks is not None:
        ax.set_xticks(xticks)


def hop_ticks(axis) -> None:
    """Integer ticks on an axis of hop counts (never a tick at 0.25 hops): 1, 2, 5 × 10^k apart."""
    axis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))
