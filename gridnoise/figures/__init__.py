"""The reference paper's figures, drawn from sweep stores by ``gridnoise report``.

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
  kurtosis on the map, frequency exceedance against τ0 and M (``observables:``, issue 12).

:func:`extra_figures` selects what a noise store holds. Fig. S1 is the report's
``theory_vs_simulation.png``.
"""

from __future__ import annotations

import xarray as xr

from ._common import draw_map, has_map, slug
from ._distributions import distribution_figure, normalized_density, suggest_observers
from ._green import green_ratio_figure, green_ratios, short_tau_prefactors
from ._nodes import node_panels
from ._noise import noise_series_figure
from ._observables import flow_map_figure, frequency_exceedance_figure
from ._rocof import arrival_figure, disturbance_figures, rocof_maps

__all__ = [
    "arrival_figure",
    "disturbance_figures",
    "distribution_figure",
    "draw_map",
    "extra_figures",
    "flow_map_figure",
    "frequency_exceedance_figure",
    "green_ratio_figure",
    "green_ratios",
    "node_panels",
    "noise_series_figure",
    "normalized_density",
    "rocof_maps",
    "short_tau_prefactors",
    "suggest_observers",
]


def _wants_node_panels(ds: xr.Dataset) -> bool:
    from gridnoise.analysis._common import config_of

    report = config_of(ds).get("report")
    return isinstance(report, dict) and bool(report.get("node_panels"))


def extra_figures(ds: xr.Dataset) -> list[tuple[str, str, object]]:
    """``(file name, description, thunk)`` of the paper figures a noise store supports."""
    out = []
    if _wants_node_panels(ds):
        for inertia in ds.inertia.values:
            out.append((f"node_panels_{slug(inertia)}.png", f"node panels ({inertia})",
                        lambda i=inertia: node_panels(ds, i)))
    if "histogram" in ds and "observer" in ds.dims:
        for inertia in ds.inertia.values:
            for m in ds.n_sources.values:
                out.append((f"angle_distributions_{slug(inertia)}_M{int(m)}.png",
                            f"angle distributions ({inertia}, M = {int(m)})",
                            lambda i=inertia, mm=m: distribution_figure(ds, i, mm)))
    if "green_g2" in ds:
        out.append(("green_ratios.png", "Green's function ratios", lambda: green_ratio_figure(ds)))
    if "noise_series" in ds:
        out.append(("noise_series.png", "noise series", lambda: noise_series_figure(ds)))
    for inertia in ds.inertia.values:  # issue 12: frequency and flow observables
        if "flow_skewness" in ds and has_map(ds):
            out.append((f"flow_map_{slug(inertia)}.png", f"flow skewness and kurtosis map "
                        f"({inertia})", lambda i=inertia: flow_map_figure(ds, i)))
        if "frequency_exceedance" in ds or "theory_frequency_exceedance" in ds:
            out.append((f"frequency_exceedance_{slug(inertia)}.png", f"frequency exceedance "
                        f"({inertia})", lambda i=inertia: frequency_exceedance_figure(ds, i)))
    return out
