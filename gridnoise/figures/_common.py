"""Helpers shared by the paper-figure reproductions: formatting, maps, job selection."""

from __future__ import annotations

import re

import numpy as np
import xarray as xr
from matplotlib.collections import LineCollection
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from gridnoise.contract import JOB_DIMS, MAP_VARIABLES

__all__ = [
    "JOB_DIMS",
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
    """Long τ0 blue, short τ0 red (paper Fig. 3), others in between."""
    order = sorted((float(t) for t in taus), reverse=True)
    palette = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange"]
    return {t: palette[k % len(palette)] for k, t in enumerate(order)}


def log_axes(ax, xticks=None) -> None:
    """Log–log axes labelled with plain numbers at 1, 2, 5 × 10^k (or at `xticks`)."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(NullFormatter())
    if xticks is not None:
        ax.set_xticks(xticks)
