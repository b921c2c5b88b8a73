"""Supplement Fig. S2: sample feed-in noise sequences for each correlation time."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from ._common import fmt, tau_colours, tau_label

__all__ = ["noise_series_figure"]


def noise_series_figure(ds: xr.Dataset) -> Figure:
    """δP(t) (pu) recorded by ``simulation.record_noise``, one row per τ0 (longest first)."""
    taus = sorted((float(t) for t in ds.tau0.values), reverse=True)
    colours = tau_colours(taus)
    pick = {"inertia": 0, "n_sources": 0, "placement": 0}
    sub = ds[
        ["noise_series", "noise_dt"] + [v for v in ("noise_skewness", "noise_kurtosis") if v in ds]
    ]
    sub = sub.isel({k: v for k, v in pick.items() if k in sub.dims}).compute()
    fig = Figure(figsize=(8.0, 2.2 * len(taus) + 0.4), layout="constrained")
    axes = fig.subplots(len(taus), 1, squeeze=False)[:, 0]
    model = ds.attrs.get("noise_model", "")
    for ax, tau in zip(axes, taus, strict=True):
        s = sub.sel(tau0=tau)
        y = s.noise_series.values
        t = np.arange(y.size) * float(s.noise_dt)
        ax.plot(t, y, "-", lw=0.7, color=colours[tau])
        ax.axhline(0.0, color="0.6", lw=0.5)
        meas = ""
        if "noise_skewness" in s and np.isfinite(float(s.noise_skewness)):
            meas = (
                f"; whole run: $a_3$ = {fmt(s.noise_skewness, 2)}, "
                f"$a_4$ = {fmt(s.noise_kurtosis, 2)}"
            )
        ax.set_title(f"{tau_label(tau)}{meas}")
        ax.set_ylabel("δP (pu)")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"Sample noise sequences ({model} model, held step values)")
    return fig
