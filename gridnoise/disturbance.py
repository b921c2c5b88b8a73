"""The wave after an abrupt power loss (paper Fig. 1): a deterministic sweep job.

A config with ``disturbance: {bus, delta_p, at, window, duration}`` instead of ``noise``
and ``sources`` runs one job per inertia profile (sweep axis ``inertia``): from the
operating point θ⁰ of `eq:powerflow`, the nonlinear swing equations (`eq:generators`)
are integrated with the injection of ``bus`` lowered by ΔP = ``delta_p`` MW / base MVA
from t = ``at`` on, and every node's rate of change of frequency (RoCoF, ∂²θ_i/∂t²,
rad/s², absolute: the system-wide frequency decline included) is recorded at every step.

Per job: ``max_rocof`` (window, node), the largest |RoCoF| in consecutive windows of
``window`` s after the step; ``arrival_time`` (node), the first time after the step at
which |RoCoF| reaches ``arrival_fraction`` of the node's own largest value over the run
(NaN where the wave has not arrived: see :data:`ARRIVAL_FLOOR`);
``max_frequency_deviation`` (node), max |θ̇|/2π in Hz; ``rocof_at_step`` (node), the
RoCoF just after the step (t = at⁺), which Newton's law fixes at the disturbed bus:
m θ̈ = −ΔP (the bus is still at θ⁰ with θ̇ = 0).

The physics (:func:`~gridnoise.dynamics.step_response`, how the RoCoF is evaluated) lives
in :mod:`gridnoise.dynamics`; it is re-exported here.
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

from gridnoise.config import ConfigError, SweepConfig
from gridnoise.dynamics import ARRIVAL_FLOOR, StepResponse, step_response
from gridnoise.dynamics import step_count as _steps
from gridnoise.layout import MAP_VARIABLES

__all__ = ["ARRIVAL_FLOOR", "StepResponse", "step_response", "build_space", "job_template", "run_job",
           "validate_for_grid", "store_attrs", "depends_on", "LAYOUT_VARIABLES"]

log = logging.getLogger(__name__)

#: Variables that depend on no physics axis (the map and the distances): stored once, over
#: ``node`` or ``branch`` only.
LAYOUT_VARIABLES = (*MAP_VARIABLES, "distance")


# --- the sweep job -------------------------------------------------------------------


def build_space(cfg: SweepConfig):
    """The parameter space of a disturbance sweep: the axis ``inertia`` only."""
    from gridnoise.job import inertia_axis
    from sweep import ParameterSpace

    return ParameterSpace([inertia_axis(cfg)], seed=cfg.seed)


def _resolve(cfg: SweepConfig, ctx, label: str):
    from gridnoise.dynamics import choose_scheme

    dist = cfg.disturbance
    return choose_scheme(ctx.system(label), dist.dt, dist.scheme.kernel)


def validate_for_grid(cfg: SweepConfig, ctx) -> None:
    """The disturbed bus exists; every profile's step is stable and fits the times.

    Raises
    ------
    ConfigError
        Naming ``disturbance.bus``, ``disturbance.dt`` or the time key.
    """
    from gridnoise.dynamics import max_stable_dt

    dist, grid = cfg.disturbance, ctx.grid
    if dist.bus not in set(grid.bus_numbers.tolist()):
        raise ConfigError(f"disturbance.bus: bus {dist.bus} is not in grid {grid.name!r} "
                          "(after preparation)")
    for entry in cfg.inertia:
        scheme, dt = _resolve(cfg, ctx, entry.name)
        bound = max_stable_dt(ctx.system(entry.name), scheme)
        if dt > bound:
            raise ConfigError(f"disturbance.dt: {dt:g} s exceeds the largest stable {scheme.value} "
                              f"step {bound:.3g} s for inertia {entry.name!r} on {grid.name} "
                              "(lower dt, or use scheme: auto / stiff)")
        for key in ("at", "window", "duration"):
            try:
                _steps(getattr(dist, key), dt, key)
            except ValueError as exc:
                raise ConfigError(f"disturbance.{key}: {exc} (inertia {entry.name!r})") from None


def job_template(cfg: SweepConfig, ctx) -> xr.Dataset:
    """One disturbance job's result (and the map of the grid, stored once)."""
    from gridnoise.layout import map_variables
    from gridnoise.network import nearest_source_distance

    grid, dist = ctx.grid, cfg.disturbance
    n, w = grid.n_buses, dist.n_windows
    bus = int(grid.index_of([dist.bus])[0])
    nan = np.full(n, np.nan)
    data = {
        "max_rocof": (("window", "node"), np.full((w, n), np.nan),
                      {"units": "rad s-2", "long_name": "largest |d2theta/dt2| in the window"}),
        "arrival_time": ("node", nan.copy(),
                         {"units": "s", "long_name": "arrival time of the wave after the step "
                          f"(|RoCoF| first reaches {dist.arrival_fraction:g} of its maximum)"}),
        "max_frequency_deviation": ("node", nan.copy(),
                                    {"units": "Hz", "long_name": "largest |dtheta/dt|/2pi after the step"}),
        "rocof_at_step": ("node", nan.copy(),
                          {"units": "rad s-2", "long_name": "d2theta/dt2 just after the step "
                           "(inertial nodes; NaN at first-order nodes)"}),
        "distance": ("node", nearest_source_distance(n, grid.edges, np.array([bus])).astype(np.int64),
                     {"units": "1", "long_name": "hops to the disturbed bus"}),
    }
    data.update(map_variables(grid))
    coords = {
        "node": ("node", grid.bus_numbers, {"long_name": "bus number of the case", "units": "1"}),
        "window": ("window", np.arange(w) * dist.window,
                   {"units": "s", "long_name": f"window start after the step (windows of {dist.window:g} s)"}),
    }
    return xr.Dataset(data, coords=coords)


def depends_on(template: xr.Dataset) -> dict[str, tuple]:
    """Layout variables: the same for every job, stored once (on no sweep axis)."""
    return {v: () for v in LAYOUT_VARIABLES if v in template}


def store_attrs(cfg: SweepConfig, ctx) -> dict:
    """Dataset attributes of a disturbance store."""
    dist, grid = cfg.disturbance, ctx.grid
    return {
        "job": "disturbance", "disturbance_bus": dist.bus, "delta_p_mw": dist.delta_p,
        "delta_p_pu": dist.delta_p / grid.base_mva, "base_mva": grid.base_mva,
        "disturbance_at": dist.at, "window": dist.window, "duration": dist.duration,
        "arrival_fraction": dist.arrival_fraction,
        "title": f"gridnoise disturbance {cfg.name!r} on {grid.name}: "
                 f"{dist.delta_p:g} MW lost at bus {dist.bus}",
        "conventions": "RoCoF = d2theta/dt2 in the frame rotating at the rated frequency "
                       "(absolute, not relative to the network mean); times after the step",
    }


def run_job(params: dict, seed, *, config_text: str) -> xr.Dataset:
    """One inertia profile's step response (deterministic: ``seed`` is unused)."""
    from gridnoise.job import context

    ctx = context(config_text)
    cfg, grid = ctx.cfg, ctx.grid
    dist = cfg.disturbance
    label = params["inertia"]
    scheme, dt = _resolve(cfg, ctx, label)
    res = step_response(ctx.system(label), int(grid.index_of([dist.bus])[0]),
                        dist.delta_p / grid.base_mva, at=dist.at, duration=dist.duration,
                        window=dist.window, dt=dt, scheme=scheme.value,
                        arrival_fraction=dist.arrival_fraction)
    out = job_template(cfg, ctx)
    out["max_rocof"][:] = res.max_rocof
    out["arrival_time"][:] = res.arrival_time
    out["max_frequency_deviation"][:] = res.max_frequency_deviation
    out["rocof_at_step"][:] = res.rocof_at_step
    log.info("disturbance %s: dt %g s (%s), peak RoCoF %.3g rad/s2", label, dt, scheme.value,
             float(np.nanmax(res.max_rocof)))
    return out
