"""Paper Figs. 4–6: normalized angle distributions at a few observation buses.

The job histograms x = δθ − mean_j δθ_j at the ``simulation.observe`` buses (variables
``histogram`` with under- and overflow in the first and last bins, ``histogram_edges`` in
rad). Here they become densities of the normalized deviation
δθ̄ = (x − ⟨x⟩)/√⟨(x − ⟨x⟩)²⟩, with ⟨x⟩ and the variance from the store's ``mean`` and
``variance`` of the node, against the standard Gaussian (dashed). For a single source at
long τ0 every node's standardized cumulants are a_p · sign(G1(s, i))^p (paper
`eq_moments`, `eq:grth`): the distributions are the same up to δθ̄ → −δθ̄ where the
Green's function G1 changes sign; the last panel mirrors each node by the sign of its
theory skewness, so that they collapse onto the source's. Each panel's title gives the
node's measured skewness and excess kurtosis with their standard errors
(``skewness_stderr``, ``kurtosis_stderr``) beside the theory's.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from ._common import LEGEND_FONTSIZE, draw_map, first_job, fmt, has_map, tau_label

__all__ = ["normalized_density", "distribution_figure", "suggest_observers"]


def normalized_density(counts, edges, mean: float, variance: float):
    """``(centres, density)`` of δθ̄ = (x − mean)/√variance from one histogram.

    ``counts`` has the B bins between under- and overflow (B + 2 entries), ``edges`` the
    B + 1 edges (rad); the density integrates to the fraction inside the range.
    """
    counts = np.asarray(counts, float)
    edges = np.asarray(edges, float)
    total = counts.sum()
    std = np.sqrt(variance)
    if not (total > 0 and std > 0 and np.all(np.isfinite(edges))):
        return np.array([]), np.array([])
    width = np.diff(edges)
    centres = 0.5 * (edges[1:] + edges[:-1])
    density = counts[1:-1] / (total * width) * std
    return (centres - mean) / std, density


def _estimate(value, stderr) -> str:
    """``0.30 ± 0.20``: the value to the decimals of its standard error (2 significant)."""
    value, stderr = float(value), float(stderr)
    if not (np.isfinite(value) and np.isfinite(stderr) and stderr > 0):
        return fmt(value, 2)
    decimals = max(0, 1 - int(np.floor(np.log10(stderr))))
    return f"{value:.{decimals}f} ± {stderr:.{decimals}f}"


def _gaussian(x):
    return np.exp(-0.5 * x * x) / np.sqrt(2.0 * np.pi)


def distribution_figure(ds: xr.Dataset, inertia, m) -> Figure:
    """Rows: τ0; columns: the observers, then all of them mirrored (log density)."""
    obs = ds.observer.values
    pos = [int(np.flatnonzero(ds.node.values == b)[0]) for b in obs]
    taus = ds.tau0.values
    mapped = has_map(ds)
    ncol = len(obs) + 1
    nrow = len(taus) + int(mapped)
    heights = ([2.2] if mapped else []) + [1.0] * len(taus)
    fig = Figure(figsize=(2.9 * ncol, 2.5 * sum(heights) + 0.6), layout="constrained")
    grid = fig.add_gridspec(nrow, ncol, height_ratios=heights)
    names = [
        v
        for v in (
            "histogram",
            "histogram_edges",
            "mean",
            "variance",
            "skewness",
            "kurtosis",
            "skewness_stderr",
            "kurtosis_stderr",
            "theory_skewness",
            "theory_kurtosis",
        )
        if v in ds
    ]
    sub = ds[names].sel(inertia=inertia, n_sources=m).isel(placement=0).compute()
    layout = ds[["is_source", "distance"]].sel(n_sources=m).isel(placement=0).compute()
    sources = np.flatnonzero(layout.is_source.values)
    if mapped:
        ax = fig.add_subplot(grid[0, 1 : ncol - 1])
        few = len(sources) <= 20
        draw_map(
            ax, ds, highlight=sources if few else None, highlight_label="source" if few else None
        )
        xy = np.column_stack([first_job(ds.bus_x).values, first_job(ds.bus_y).values])
        if not few:
            ax.scatter(*xy[sources].T, s=8, color="deeppink", zorder=3, lw=0, label="sources")
        for k, p in enumerate(pos):
            ax.scatter(
                *xy[p],
                s=40,
                color=f"C{k}",
                zorder=4,
                edgecolors="k",
                linewidths=0.5,
                label=f"bus {obs[k]}",
            )
        ax.legend(fontsize=LEGEND_FONTSIZE, loc="center left", bbox_to_anchor=(1.02, 0.5))
        ax.set_title(
            f"{len(sources)} source{'s' if len(sources) != 1 else ''} (pink) and the "
            "observation buses",
            fontsize=9,
        )
    x = np.linspace(-5, 5, 201)
    for r, tau in enumerate(taus):
        s = sub.sel(tau0=tau)
        row = r + int(mapped)
        mirror = fig.add_subplot(grid[row, ncol - 1])
        for k, (b, p) in enumerate(zip(obs, pos, strict=True)):
            ax = fig.add_subplot(grid[row, k])
            c, dens = normalized_density(
                s.histogram.values[k],
                s.histogram_edges.values[k],
                float(s["mean"].values[p]),
                float(s.variance.values[p]),
            )
            ax.plot(x, _gaussian(x), "k--", lw=0.8, label="Gaussian")
            ax.step(c, dens, where="mid", color=f"C{k}", lw=1.2)
            hops = int(layout.distance.values[p])
            role = "source" if hops == 0 else f"{hops} hop{'' if hops == 1 else 's'} to a source"
            lines = [f"bus {b} ({role})"]
            for name, short in (("skewness", "skew"), ("kurtosis", "kurt")):
                err = s[f"{name}_stderr"].values[p] if f"{name}_stderr" in s else np.nan
                line = f"{short} {_estimate(s[name].values[p], err)}"
                if f"theory_{name}" in s:
                    line += f" (theory {fmt(s[f'theory_{name}'].values[p], 2)})"
                lines.append(line)
            ax.set_title("\n".join(lines).replace("-", "−"), fontsize=9)
            ax.set_xlim(-5, 5)
            ax.set_xlabel(r"$\delta\bar\theta = \delta\theta/\sqrt{\langle\delta\theta^2\rangle}$")
            if k == 0:
                ax.set_ylabel(f"{tau_label(tau)}\nprobability density")
            sign = np.sign(s.theory_skewness.values[p]) or 1.0
            ok = dens > 0
            mirror.plot(
                sign * c[ok],
                dens[ok],
                "-",
                color=f"C{k}",
                lw=1.0,
                label=f"bus {b}{' (mirrored)' if sign < 0 else ''}",
            )
        mirror.plot(x, _gaussian(x), "k--", lw=0.8, label="Gaussian")
        mirror.set_yscale("log")
        mirror.set_ylim(1e-4, 1.0)
        mirror.set_xlim(-5, 5)
        mirror.set_xlabel(r"sign(theory skewness) $\cdot\, \delta\bar\theta$")
        mirror.set_title(
            "all, mirrored by the sign of the\ntheory skewness (log density)", fontsize=9
        )
        mirror.legend(fontsize=LEGEND_FONTSIZE, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle(
        f"Normalized angle distributions, $M$ = {m}, inertia {inertia} ({ds.attrs.get('grid', '')})",
        fontsize=10,
    )
    return fig


def suggest_observers(grid, op, source_bus: int, n_far: int = 3) -> dict[str, list[int]]:
    """Observation buses like the paper's Fig. 4: the source, a near node, far nodes.

    The near node is the farthest bus within two hops whose G1(s, i) = L⁺_si has the
    source's sign (same distribution); the far nodes have the opposite sign (the
    distribution flips, `eq:grth`), sit at about 40 %, 70 % and 100 % of the largest hop
    distance from the source, and are taken among the buses whose |G1(s, i)| is above the
    median of their sign class: near a sign change of G1 the variance is small and the
    long-τ0 limit is reached only at much longer τ0.

    Returns
    -------
    dict
        ``source``, ``near``, ``far``: bus numbers; ``hops`` and ``g1_sign`` of each, by bus.
    """
    from gridnoise.network import nearest_source_distance
    from gridnoise.theory import green_function

    s = int(grid.index_of([source_bus])[0])
    g1 = green_function(op.laplacian, s, 1)
    hops = nearest_source_distance(grid.n_buses, grid.edges, np.array([s]))
    same = np.sign(g1) == np.sign(g1[s])
    near = [i for i in np.argsort(-hops) if 1 <= hops[i] <= 2 and same[i]][:1]
    strong = ~same & (np.abs(g1) >= np.median(np.abs(g1[~same]))) if (~same).any() else ~same
    far: list[int] = []
    for q in np.linspace(0.4, 1.0, n_far):
        cand = np.flatnonzero(strong & ~np.isin(np.arange(grid.n_buses), far))
        if cand.size:
            far.append(int(cand[np.argmin(np.abs(hops[cand] - q * hops[strong].max()))]))
    chosen = [s] + near + far
    bus = grid.bus_numbers
    return {
        "source": [int(bus[s])],
        "near": [int(bus[i]) for i in near],
        "far": [int(bus[i]) for i in far],
        "hops": {int(bus[i]): int(hops[i]) for i in chosen},
        "g1_sign": {int(bus[i]): int(np.sign(g1[i])) for i in chosen},
    }
