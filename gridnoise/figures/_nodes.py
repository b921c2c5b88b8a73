"""Paper Fig. 3: skewness and kurtosis node by node, one column per number of sources."""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from ._common import (
    STATISTIC_LABELS,
    draw_map,
    fmt,
    has_map,
    outside_legend,
    tau_colours,
    tau_label,
)

__all__ = ["node_panels"]

log = logging.getLogger(__name__)

_STATS = ("skewness", "kurtosis")
_ROW_TITLE = {
    "raw": "measured",
    "corrected": "corrected for the shared noise realisation",
    "theory": "exact theory",
}
_SYMBOL = {"skewness": "a_3", "kurtosis": "a_4"}


def _a(ds: xr.Dataset, stat: str, tau) -> str:
    from gridnoise.analysis import injected_cumulants

    a3, a4 = injected_cumulants(ds)
    a = a3 if stat == "skewness" else a4
    return fmt(a.sel(tau0=tau) if "tau0" in a.dims else a)


def _estimates(ds: xr.Dataset, inertia) -> dict[str, xr.Dataset]:
    """``{"raw": ..., "corrected": ...}`` at placement 0 (empty without a simulation)."""
    from gridnoise.analysis import corrected_cumulants

    if "skewness" not in ds or not bool(ds.skewness.notnull().any()):
        return {}
    names = [f"{s}{e}" for s in _STATS for e in ("", "_stderr")]
    pick = dict(inertia=inertia, placement=ds.placement.values[0])
    out = {"raw": ds[names].sel(pick).compute()}
    corrected = corrected_cumulants(ds)[names].sel(pick).compute()
    if bool(corrected.skewness.notnull().any()):
        out["corrected"] = corrected
    return out


def node_panels(ds: xr.Dataset, inertia) -> Figure | None:
    """Per-node skewness and kurtosis, measured and corrected, against the exact theory.

    Columns: numbers of sources M (placement 0). Rows: a map with the sources (when the
    store holds one); then per statistic the measured values and the common-mode-
    corrected ones (:func:`gridnoise.analysis.corrected_cumulants`), each node a marker
    with its error bar (every node's), the theory a line beneath them. Nodes are ranked by
    their theory value along x, so the theory is a rising curve and the universality at long
    τ0 (every node at ±a_p) is a plateau. Colours: τ0 (:func:`tau_colours`: long blue,
    short red).
    Returns None (with a log line) when the store holds no finished job for ``inertia``.
    """
    theory = ds[[f"theory_{s}" for s in _STATS]].sel(inertia=inertia)
    theory = theory.sel(placement=ds.placement.values[0]).compute()
    if not bool(theory.theory_skewness.notnull().any()):
        log.warning("node panels (%s): no finished job, figure skipped", inertia)
        return None
    est = _estimates(ds, inertia)
    kinds = list(est) or ["theory"]
    rows = [(stat, kind) for stat in _STATS for kind in kinds]
    mapped = has_map(ds)
    ms, taus = ds.n_sources.values, ds.tau0.values
    n_rows = len(rows) + mapped
    fig = Figure(figsize=(4.0 * len(ms) + 3.2, 2.5 * n_rows), layout="constrained")
    axes = fig.subplots(n_rows, len(ms), squeeze=False)
    for c, m in enumerate(ms):
        title = f"$M$ = {int(m)} source{'' if m == 1 else 's'}"
        if mapped:
            src = ds.is_source.sel(n_sources=m).isel(placement=0).values
            draw_map(axes[0, c], ds, highlight=np.flatnonzero(src), highlight_label="sources")
        axes[0, c].set_title(title)
        for r, (stat, kind) in enumerate(rows, start=int(mapped)):
            ax = axes[r, c]
            _panel(ax, ds, stat, theory.sel(n_sources=m), est.get(kind), m, taus)
            ax.set_ylabel(f"{STATISTIC_LABELS[stat]}\n{_ROW_TITLE[kind]}")
            if r == n_rows - 1:
                ax.set_xlabel("nodes, ranked by the theory value")
            if c == len(ms) - 1:
                outside_legend(ax)
        for stat in _STATS:  # measured and corrected of one statistic on one scale
            group = [axes[r, c] for r, row in enumerate(rows, start=int(mapped)) if row[0] == stat]
            values = [theory.sel(n_sources=m)[f"theory_{stat}"].values.ravel()]
            values += [e[stat].sel(n_sources=m).values.ravel() for e in est.values()]
            for a in group:
                a.set_ylim(*_limits(np.concatenate(values)))
    fig.suptitle(
        f"Angle skewness and excess kurtosis per node ({ds.attrs.get('grid', '')}, "
        f"inertia {inertia})\nsimulation: every node with its standard error; theory: lines"
    )
    return fig


def _limits(values: np.ndarray) -> tuple[float, float]:
    """y-limits that hold the estimates (1st–99th percentile) and the theory, not the bars.

    Error bars past them are clipped at the frame (large bars are unconstrained nodes).
    """
    v = values[np.isfinite(values)]
    if v.size == 0:
        return -1.0, 1.0
    lo, hi = np.percentile(v, [1, 99])
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    pad = 0.12 * (hi - lo or 1.0)
    return float(lo - pad), float(hi + pad)


def _panel(ax, ds, stat: str, theory: xr.Dataset, sim: xr.Dataset | None, m, taus) -> None:
    colours = tau_colours(taus)
    for tau in sorted(taus, reverse=True):
        col = colours[float(tau)]
        th = theory.sel(tau0=tau)[f"theory_{stat}"].values
        order = np.argsort(np.nan_to_num(th, nan=np.inf))
        rank = np.arange(order.size)
        a = f"${_SYMBOL[stat]}$ = {_a(ds, stat, tau)}"
        if sim is not None:
            s = sim.sel(n_sources=m, tau0=tau)
            ax.errorbar(
                rank,
                s[stat].values[order],
                yerr=s[f"{stat}_stderr"].values[order],
                fmt="o",
                ms=2.5,
                mew=0,
                elinewidth=0.5,
                capsize=0,
                color=col,
                ecolor=col,
                alpha=0.6,
                zorder=4,
                label=f"simulation, {tau_label(tau)} ({a})",
            )
        ax.plot(
            rank, th[order], "-", color=col, lw=1.4, zorder=3, label=f"theory, {tau_label(tau)}"
        )
    ax.axhline(0.0, color="0.6", lw=0.5, zorder=1)
