"""Every figure of ``gridnoise report``: the report's own and the reference paper's.

- :func:`distance_decay_figure` — per-node |skewness|, |kurtosis| against hops, fitted
  decays (``distance_decay_<inertia>.png``);
- :func:`berry_esseen_figure` — log–log cumulants against M and against the
  participation number (``berry_esseen_<inertia>.png``);
- :func:`correlated_berry_esseen_figure` — the same against M for each source correlation
  ρ, with the common factor's saturation level (``berry_esseen_correlated_<inertia>.png``);
- :func:`theory_vs_simulation_figure` — Fig. S1: simulation against theory per node
  (``theory_vs_simulation.png``);
- :func:`disturbance_figures` — Fig. 1: RoCoF maps per time window and arrival times of
  the wave after a step loss of power (stores of ``disturbance:`` configs);
- :func:`node_panels` — Fig. 3: skewness and kurtosis per node for each M and τ0
  (``report: {node_panels: true}``);
- :func:`green_ratio_figure` — Fig. G: G3/G2^{3/2} and G4/G2² against distance
  (``theory: {green_functions: true}``);
- :func:`distribution_figure` — Figs. 4–6: normalized angle distributions at the
  ``simulation.observe`` buses; :func:`suggest_observers` picks such buses;
- :func:`noise_series_figure` — Fig. S2: sample noise sequences
  (``simulation: {record_noise: K}``);
- :func:`flow_map_figure`, :func:`frequency_exceedance_figure` — line flows' skewness and
  kurtosis on the map, frequency exceedance against τ0 and M (``observables:``).

What a figure draws can be checked without its store: :func:`figure_digest` hashes its
artists' data and style, :class:`gridnoise.recipes.FigureRecipe` holds the function and the data it drew
from (stored in the PNG files of ``docs/figures/`` by ``python -m gridnoise.docs``), drawn
again in :func:`gridnoise.recipes.drawing_style`.

:func:`extra_figures` selects the paper figures a noise store holds. :func:`fmt`, :func:`slug` and :func:`table` format numbers,
file names and Markdown tables for the report's summary. The style of every figure is
:data:`FIGURE_STYLE` (matplotlib rc settings: legends of at least 9 pt, TrueType text in
PDF, text as text in SVG); colours are one per τ0 (:func:`tau_colours`, longest blue,
next red) and one per inertia profile (:func:`inertia_colours`), the same in every figure.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import xarray as xr
from matplotlib.figure import Figure

from ._agreement import theory_vs_simulation_figure
from ._berry_esseen import (
    berry_esseen_figure,
    correlated_berry_esseen_figure,
    correlated_berry_esseen_table,
)
from ._common import (
    FIGURE_STYLE,
    INERTIA_PALETTE,
    TAU_PALETTE,
    PlainLogLocator,
    draw_map,
    fmt,
    has_map,
    hop_ticks,
    inertia_colours,
    slug,
    table,
    tau_colours,
)
from ._decay import decay_length_text, distance_decay_figure
from ._digest import SIGNIFICANT_DIGITS, figure_digest, figure_digest_lines
from ._distributions import distribution_figure, normalized_density, suggest_observers
from ._green import green_ratio_figure, green_ratios, short_tau_prefactors
from ._nodes import node_panels
from ._noise import noise_series_figure
from ._observables import flow_map_figure, frequency_exceedance_figure
from ._rocof import HZ_PER_S, arrival_figure, disturbance_figures, disturbance_recipes, rocof_maps

__all__ = [
    "FIGURE_STYLE",
    "HZ_PER_S",
    "INERTIA_PALETTE",
    "SIGNIFICANT_DIGITS",
    "TAU_PALETTE",
    "PlainLogLocator",
    "arrival_figure",
    "berry_esseen_figure",
    "correlated_berry_esseen_figure",
    "correlated_berry_esseen_table",
    "decay_length_text",
    "distance_decay_figure",
    "disturbance_figures",
    "disturbance_recipes",
    "distribution_figure",
    "draw_map",
    "extra_figures",
    "figure_digest",
    "figure_digest_lines",
    "fmt",
    "flow_map_figure",
    "frequency_exceedance_figure",
    "green_ratio_figure",
    "green_ratios",
    "hop_ticks",
    "inertia_colours",
    "node_panels",
    "noise_series_figure",
    "normalized_density",
    "rocof_maps",
    "short_tau_prefactors",
    "slug",
    "suggest_observers",
    "table",
    "tau_colours",
    "theory_vs_simulation_figure",
]


def _wants_node_panels(ds: xr.Dataset) -> bool:
    from gridnoise.analysis import config_of

    report = config_of(ds).get("report")
    return isinstance(report, dict) and bool(report.get("node_panels"))


def extra_figures(ds: xr.Dataset) -> list[tuple[str, str, Callable[[], Figure | None]]]:
    """``(file name, description, thunk)`` of the paper figures a noise store supports."""
    out: list[tuple[str, str, Callable[[], Figure | None]]] = []
    if _wants_node_panels(ds):
        for inertia in ds.inertia.values:
            out.append(
                (
                    f"node_panels_{slug(inertia)}.png",
                    f"node panels ({inertia})",
                    partial(node_panels, ds, inertia),
                )
            )
    if "histogram" in ds and "observer" in ds.dims:
        for inertia in ds.inertia.values:
            for m in ds.n_sources.values:
                out.append(
                    (
                        f"angle_distributions_{slug(inertia)}_M{int(m)}.png",
                        f"angle distributions ({inertia}, M = {int(m)})",
                        partial(distribution_figure, ds, inertia, m),
                    )
                )
    if "green_g2" in ds:
        out.append(("green_ratios.png", "Green's function ratios", partial(green_ratio_figure, ds)))
    if "noise_series" in ds:
        out.append(("noise_series.png", "noise series", partial(noise_series_figure, ds)))
    for inertia in ds.inertia.values:  # frequency and flow observables
        if "flow_skewness" in ds and has_map(ds):
            out.append(
                (
                    f"flow_map_{slug(inertia)}.png",
                    f"flow skewness and kurtosis map ({inertia})",
                    partial(flow_map_figure, ds, inertia),
                )
            )
        if "frequency_exceedance" in ds or "theory_frequency_exceedance" in ds:
            out.append(
                (
                    f"frequency_exceedance_{slug(inertia)}.png",
                    f"frequency exceedance ({inertia})",
                    partial(frequency_exceedance_figure, ds, inertia),
                )
            )
    return out
