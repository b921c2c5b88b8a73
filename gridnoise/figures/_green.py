"""Paper Fig. G: ratios of multi-particle Green's functions against distance.

In the white-noise limit τ0 → 0 without inertia (m = 0, uniform d), the p-th cumulant
of the angle under Lévy-driven OU feed-in (stationary σ, a_p) is
κ_p → p a_p σ^p τ0^{p−1} d^{1−p} Σ_s G_p(s, i) (:func:`gridnoise.theory.short_tau_cumulant`),
so the standardized skewness and excess kurtosis are

    skewness → (3 / 2^{3/2}) a3 (τ0/d)^{1/2} G3 / G2^{3/2},
    kurtosis → a4 (τ0/d) G4 / G2²,

with G_p = Σ_s G_p(s, i) in pu⁻¹: G3/G2^{3/2} is in pu^{1/2} and G4/G2² in pu, and
τ0/d (s / pu s) makes the products dimensionless. The ratios are what the figure
shows; the exact theory of the same store (``theory_skewness``, ``theory_kurtosis`` at
its smallest τ0, when the profile has m = 0) divided by those prefactors is overlaid as
a check of the stated prefactors.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from ._common import TAU0, fmt, hop_summary, hop_ticks, outside_legend

__all__ = ["green_ratio_figure", "green_ratios", "short_tau_prefactors"]

logger = logging.getLogger(__name__)


def green_ratios(ds: xr.Dataset) -> xr.Dataset:
    """``ratio3 = G3/G2^{3/2}`` (pu^(1/2)) and ``ratio4 = G4/G2²`` (pu) over the layout dims."""
    g2, g3, g4 = (ds[f"green_g{p}"] for p in (2, 3, 4))
    return xr.Dataset({"ratio3": g3 / g2**1.5, "ratio4": g4 / g2**2})


def short_tau_prefactors(a3: float, a4: float, tau0: float, d: float) -> tuple[float, float]:
    """Factors turning G3/G2^{3/2} into skewness and G4/G2² into excess kurtosis (m = 0)."""
    r = tau0 / d
    return 3.0 / 2.0**1.5 * a3 * math.sqrt(r), a4 * r


def _first_order_damping(ds: xr.Dataset, inertia) -> float | None:
    """Uniform d of an inertia entry with m = 0 everywhere, else None."""
    from gridnoise.config import parse_config

    try:
        cfg = parse_config(ds.attrs["config"])
    except Exception:  # an old or foreign store: no overlay
        return None
    entry = next((e for e in cfg.inertia if e.name == str(inertia)), None)
    if entry is None:
        return None
    if entry.profile == "kuramoto":
        return 1.0
    if entry.profile == "homogeneous" and entry.m == 0:
        return float(entry.d if entry.d is not None else 0.5)
    return None


def _per_hop(hops, values):
    levels = np.unique(hops)
    med = [
        np.nanmedian(values[hops == h]) if np.isfinite(values[hops == h]).any() else np.nan
        for h in levels
    ]
    return levels, np.asarray(med)


def green_ratio_figure(ds: xr.Dataset) -> Figure:
    """|G3/G2^(3/2)| and |G4/G2²| against hops to the source, with the prefactors stated."""
    from gridnoise.analysis import injected_cumulants

    m = int(ds.n_sources.min())
    ratios = green_ratios(ds.sel(n_sources=m)).compute()
    hops = ds.distance.sel(n_sources=m).values.ravel()
    a3, a4 = (float(np.ravel(a.values)[0]) for a in injected_cumulants(ds))
    inertia = ds.inertia.values[0]
    d = _first_order_damping(ds, inertia)
    tau = float(ds.tau0.min())
    fig = Figure(figsize=(10.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    spec = (
        ("ratio3", "skewness", r"$|G_3 / G_2^{3/2}|$ (pu$^{1/2}$)"),
        ("ratio4", "kurtosis", r"$|G_4 / G_2^2|$ (pu)"),
    )
    pref = short_tau_prefactors(a3, a4, tau, d) if d is not None else None
    jitter = 0.1 * np.random.default_rng(0).standard_normal(hops.size)
    for k, (ax, (name, stat, label)) in enumerate(zip(axes, spec, strict=True)):
        v = ratios[name].values.ravel()
        pos = v > 0
        hop_summary(ax, hops, np.abs(v), "0.45", label="nodes per hop (box: 25–75 %)")
        ax.plot(
            (hops + jitter)[~pos],
            -v[~pos],
            "o",
            ms=2.5,
            mfc="none",
            mew=0.5,
            alpha=0.6,
            color="tab:red",
            label="nodes with G ratio < 0 (|·| shown)",
        )
        lv, med = _per_hop(hops, np.abs(v))
        ax.plot(lv, med, "-", color="tab:blue", lw=1.5, label="median per hop")
        th = f"theory_{stat}"
        if pref is not None and th in ds and pref[k] != 0:
            exact = ds[th].sel(n_sources=m, tau0=tau, inertia=inertia).values.ravel() / pref[k]
            lv, med = _per_hop(hops, np.abs(exact))
            ax.plot(
                lv,
                med,
                "--",
                color="tab:orange",
                lw=1.5,
                label=f"exact theory at {TAU0} = {fmt(tau)} s / prefactor (median)",
            )
        ax.set_yscale("log")
        ax.set_xlabel("hops to the source")
        hop_ticks(ax.xaxis)
        ax.set_ylabel(label)
    outside_legend(axes[-1])
    axes[0].set_title(
        r"skewness $\to (3/2^{3/2})\, a_3 (\tau_0/d)^{1/2}\, G_3/G_2^{3/2}$", fontsize=10
    )
    axes[1].set_title(r"excess kurtosis $\to a_4 (\tau_0/d)\, G_4/G_2^2$", fontsize=10)
    note = (
        r"$m = 0$, Lévy-driven OU feed-in, $\tau_0 \to 0$: "
        r"$\kappa_p \to p\, a_p \sigma^p \tau_0^{p-1} d^{1-p} G_p$." + "\n"
        f"This store: $a_3$ = {fmt(a3)}, $a_4$ = {fmt(a4)}"
    )
    if d is not None:
        note += (
            f", $d$ = {fmt(d)} pu s, {TAU0} = {fmt(tau)} s:\nskewness = {fmt(pref[0])} "
            r"$\times G_3/G_2^{3/2}$, "
            + f"excess kurtosis = {fmt(pref[1])} "
            + r"$\times G_4/G_2^2$"
        )
    fig.suptitle(
        f"Green's function ratios on {ds.attrs.get('grid', '')} "
        f"({ds.sizes.get('placement', 1)} single-source placements)\n{note}",
        fontsize=9,
    )
    return fig
