"""Distance decay: per-node |skewness| and |kurtosis| against hops, with fitted decays."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._common import STATISTIC_NAMES, fmt

__all__ = ["distance_decay_figure"]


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
    """
    stats = list(dd_theory.statistic.values)
    taus = dd_theory.tau0.values
    fig = Figure(figsize=(3.4 * len(taus), 3.0 * len(stats)), layout="constrained")
    axes = fig.subplots(len(stats), len(taus), squeeze=False)
    r = ds.distance.sel(n_sources=m).transpose("placement", "node").compute()
    for i, stat in enumerate(stats):
        th, _ = _node_values(ds, stat, inertia, m, scales.get(stat), theory=True)
        sim, err = _node_values(ds, stat, inertia, m, scales.get(stat)) if has_sim else (None, None)
        for j, tau in enumerate(taus):
            ax = axes[i, j]
            rr = r.values.ravel()
            jitter = 0.08 * np.random.default_rng(0).standard_normal(rr.size)
            if sim is not None:
                ax.errorbar(
                    rr + jitter,
                    sim.sel(tau0=tau).values.ravel(),
                    yerr=None if err is None else err.sel(tau0=tau).values.ravel(),
                    fmt=".",
                    ms=3,
                    alpha=0.5,
                    color="C0",
                    label="simulation (nodes)",
                )
            ax.plot(
                rr - jitter,
                th.sel(tau0=tau).values.ravel(),
                "x",
                ms=3,
                color="C1",
                alpha=0.6,
                label="theory (nodes)",
            )
            for dd, color, label in ((dd_sim, "C0", "simulation"), (dd_theory, "C1", "theory")):
                if dd is None:
                    continue
                c = dd.sel(statistic=stat, inertia=inertia, tau0=tau, n_sources=m)
                fit_r = (
                    np.linspace(0, float(np.nanmax(c.distance_mean)), 100)
                    if np.isfinite(c.distance_mean).any()
                    else []
                )
                ell = float(c.decay_length)
                if np.isfinite(float(c.amplitude)):
                    k = 0.0 if not np.isfinite(ell) or ell == 0 else 1.0 / ell
                    ax.plot(
                        fit_r,
                        float(c.amplitude) * np.exp(-k * np.asarray(fit_r)) + float(c.offset),
                        "-",
                        color=color,
                        lw=1.5,
                        label=f"{label} fit, ℓ = {fmt(ell, 2)}",
                    )
            norm = f" / |a{3 if stat == 'skewness' else 4}|" if stat in scales else ""
            ax.set_title(f"τ0 = {fmt(tau)} s")
            ax.set_xlabel("hops to the nearest source")
            ax.set_ylabel(f"|{STATISTIC_NAMES[stat]}|{norm} (1)")
            ax.legend(fontsize=6)
    fig.suptitle(f"Distance decay, M = {m}, inertia: {inertia}")
    return fig
