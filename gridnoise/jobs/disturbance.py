"""The disturbance job kind: one inertia profile's wave after a step loss of power.

Parameter space: the axis ``inertia`` only. A job integrates the nonlinear swing
equations through the step (:func:`gridnoise.dynamics.step_response`, the physics)
and stores the RoCoF variables of :mod:`gridnoise.contract` per node and window; the
map and the distances to the disturbed bus are the same for every job (stored once).
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

from gridnoise.config import ConfigError, SweepConfig
from gridnoise.contract import (
    COORDINATES,
    DISTURBANCE_DISTANCE,
    DISTURBANCE_VARIABLES,
    MAP_VARIABLES,
    NODE,
    NODE_ATTRS,
    VARIABLES,
)
from gridnoise.jobs._context import JobContext, check_stable_step, context, inertia_axis, systems
from gridnoise.jobs._costs import JobCost

__all__ = [
    "LAYOUT_VARIABLES",
    "build_space",
    "validate_for_grid",
    "job_cost",
    "job_template",
    "store_depends_on",
    "store_attrs",
    "run_job",
    "run",
]

log = logging.getLogger(__name__)

#: Variables that depend on no physics axis (the map and the distances): stored once, over
#: ``node`` or ``branch`` only.
LAYOUT_VARIABLES = (*MAP_VARIABLES, "distance")


def build_space(cfg: SweepConfig, ctx: JobContext | None = None):
    """The parameter space of a disturbance sweep: the axis ``inertia`` only."""
    from sweep import ParameterSpace

    return ParameterSpace([inertia_axis(cfg)], seed=cfg.seed)


def _resolve(cfg: SweepConfig, ctx: JobContext, label: str):
    from gridnoise.dynamics import choose_scheme

    dist = cfg.disturbance
    return choose_scheme(ctx.system(label), dist.dt, dist.scheme)


def schemes(cfg: SweepConfig, ctx: JobContext) -> set:
    """The integration schemes the jobs use (one per inertia entry)."""
    return {_resolve(cfg, ctx, entry.name)[0] for entry in cfg.inertia}


def validate_for_grid(cfg: SweepConfig, ctx: JobContext) -> None:
    """The disturbed bus exists; every profile's step is stable and fits the times.

    Raises
    ------
    ConfigError
        Naming ``inertia.k``, ``disturbance.bus``, ``disturbance.dt`` or the time key.
    """
    from gridnoise.dynamics import step_count as _steps  # the physics' own rule (step_response)

    by_label = systems(cfg, ctx)
    dist, grid = cfg.disturbance, ctx.grid
    if dist.bus not in set(grid.bus_numbers.tolist()):
        raise ConfigError(
            f"disturbance.bus: bus {dist.bus} is not in grid {grid.name!r} (after preparation)"
        )
    for entry in cfg.inertia:
        scheme, dt = _resolve(cfg, ctx, entry.name)
        check_stable_step("disturbance.dt", by_label[entry.name], scheme, dt, entry.name, grid.name)
        for key in ("at", "window", "duration"):
            try:
                _steps(getattr(dist, key), dt, key)
            except ValueError as exc:
                raise ConfigError(f"disturbance.{key}: {exc} (inertia {entry.name!r})") from None


def job_cost(cfg: SweepConfig, ctx: JobContext) -> JobCost:
    """A lower bound of the largest job's cost (:class:`~gridnoise.jobs.JobCost`).

    One trajectory of ``duration / dt`` steps of every node, of which the steps from
    ``at`` on are kept: at least 8 bytes a node and step in float64 (the angle, or the
    acceleration and speed at inertial nodes) and 4 of |RoCoF| in float32
    (:func:`gridnoise.dynamics.step_response`); and the result's ``max_rocof``, 8 bytes
    a node and window.
    """
    dist, n = cfg.disturbance, ctx.grid.n_buses
    dts = [_resolve(cfg, ctx, entry.name)[1] for entry in cfg.inertia]
    dt = min(dts)
    steps, kept = dist.duration / dt, (dist.duration - dist.at) / dt
    return JobCost(
        node_steps=float(n) * steps,
        steps_what=f"{n} nodes x {steps:.3g} steps of {dt:g} s",
        time_keys="disturbance.duration or disturbance.dt",
        memory=12.0 * n * kept + 8.0 * n * dist.n_windows,
        memory_what=f"the trajectory of {n} nodes x {kept:.3g} steps, "
        f"{dist.n_windows:.3g} windows of max_rocof",
        memory_keys="disturbance.duration or disturbance.dt",
    )


def job_template(cfg: SweepConfig, ctx: JobContext) -> xr.Dataset:
    """One disturbance job's result (and the map of the grid, stored once)."""
    from gridnoise.layout import map_variables
    from gridnoise.network import nearest_source_distance

    grid, dist = ctx.grid, cfg.disturbance
    n, w = grid.n_buses, dist.n_windows
    bus = int(grid.index_of([dist.bus])[0])
    shapes = {"max_rocof": (w, n)}
    fields = {"arrival_time": {"arrival_fraction": dist.arrival_fraction}}
    data = {
        name: (
            VARIABLES[name].dims,
            np.full(shapes.get(name, n), np.nan),
            VARIABLES[name].attrs(**fields.get(name, {})),
        )
        for name in DISTURBANCE_VARIABLES
    }
    hops = nearest_source_distance(n, grid.edges, np.array([bus])).astype(np.int64)
    data["distance"] = (DISTURBANCE_DISTANCE.dims, hops, DISTURBANCE_DISTANCE.attrs())
    data.update(map_variables(grid))
    window = COORDINATES["window"]
    coords = {
        NODE: (NODE, grid.bus_numbers, dict(NODE_ATTRS)),
        "window": ("window", np.arange(w) * dist.window, window.attrs(window=dist.window)),
    }
    return xr.Dataset(data, coords=coords)


def store_depends_on(cfg: SweepConfig, template: xr.Dataset) -> dict[str, tuple]:
    """Layout variables: the same for every job, stored once (on no sweep axis)."""
    return {v: () for v in LAYOUT_VARIABLES if v in template}


def store_attrs(cfg: SweepConfig, ctx: JobContext) -> dict:
    """Dataset attributes of a disturbance store."""
    dist, grid = cfg.disturbance, ctx.grid
    return {
        "job": "disturbance",
        "disturbance_bus": dist.bus,
        "delta_p_mw": dist.delta_p,
        "delta_p_pu": dist.delta_p / grid.base_mva,
        "base_mva": grid.base_mva,
        "disturbance_at": dist.at,
        "window": dist.window,
        "duration": dist.duration,
        "arrival_fraction": dist.arrival_fraction,
        "title": f"gridnoise disturbance {cfg.name!r} on {grid.name}: "
        f"{dist.delta_p:g} MW lost at bus {dist.bus}",
        "comment": "RoCoF = d2theta/dt2 in the frame rotating at the rated frequency "
        "(absolute, not relative to the network mean); times after the step",
    }


def run_job(params: dict, seed, *, config_text: str) -> xr.Dataset:
    """One inertia profile's step response (deterministic: ``seed`` is unused)."""
    from gridnoise.dynamics import step_response

    ctx = context(config_text)
    cfg, grid = ctx.cfg, ctx.grid
    dist = cfg.disturbance
    label = params["inertia"]
    scheme, dt = _resolve(cfg, ctx, label)
    res = step_response(
        ctx.system(label),
        int(grid.index_of([dist.bus])[0]),
        dist.delta_p / grid.base_mva,
        at=dist.at,
        duration=dist.duration,
        window=dist.window,
        dt=dt,
        scheme=scheme.value,
        arrival_fraction=dist.arrival_fraction,
    )
    out = job_template(cfg, ctx)
    for name in DISTURBANCE_VARIABLES:
        out[name][:] = getattr(res, name)
    log.info(
        "disturbance %s: dt %g s (%s), peak RoCoF %.3g rad/s2",
        label,
        dt,
        scheme.value,
        float(np.nanmax(res.max_rocof)),
    )
    return out


#: The :class:`~gridnoise.jobs.JobKind` entry point.
run = run_job
