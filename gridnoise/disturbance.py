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

How the RoCoF is evaluated: at inertial nodes (m > 0) from the state, θ̈ = (P + δP −
Σ_j B_ij sin(θ_i − θ_j) − d θ̇)/m, exact at every step (including t = at⁺); at
first-order nodes (m = 0) by the central second difference of θ over the step, which
stays accurate where d is tiny (evaluating d/dt[(P − F)/d] from the state would amplify
the integrator's error by L_ii/d ~ 10⁸). First-order nodes get no sample at the step
itself (their θ̇ jumps there: a first-order disturbed bus has an impulse in θ̈); their
first sample is at ``at + dt``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from gridnoise.config import ConfigError, SweepConfig
from gridnoise.layout import MAP_VARIABLES

__all__ = ["StepResponse", "step_response", "build_space", "job_template", "run_job",
           "validate_for_grid", "store_attrs", "depends_on", "LAYOUT_VARIABLES"]

log = logging.getLogger(__name__)

#: A node whose largest |RoCoF| stays below this fraction of the largest over all nodes
#: has not been reached by the wave within the run (its arrival time is NaN): what is left
#: there is the operating point's residual mismatch (~1e-12 pu) and the wave's precursor.
ARRIVAL_FLOOR = 1e-6
#: Variables that depend on no physics axis (the map and the distances): stored once, over
#: ``node`` or ``branch`` only.
LAYOUT_VARIABLES = (*MAP_VARIABLES, "distance")


@dataclass(frozen=True, eq=False)
class StepResponse:
    """What one step disturbance does to every node.

    Attributes
    ----------
    window_start : ndarray (W,)
        Start of each window after the step (s).
    max_rocof : ndarray (W, N)
        Largest |∂²θ_i/∂t²| in each window (rad/s²).
    arrival_time : ndarray (N,)
        First time after the step with |RoCoF| ≥ ``arrival_fraction`` × the node's own
        largest |RoCoF| (s); NaN for a node the wave has not reached within the run (its
        largest |RoCoF| below ``ARRIVAL_FLOOR`` × the largest over all nodes). A node the
        front is still reaching at the end of the run gets a time close to the end.
    max_frequency_deviation : ndarray (N,)
        Largest |θ̇_i|/2π after the step (Hz).
    rocof_at_step : ndarray (N,)
        Signed RoCoF at t = at⁺ (rad/s²); NaN at first-order nodes.
    dt : float
        Step (s).
    scheme : str
        ``rk4`` or ``ros34pw2``.
    """

    window_start: np.ndarray
    max_rocof: np.ndarray
    arrival_time: np.ndarray
    max_frequency_deviation: np.ndarray
    rocof_at_step: np.ndarray
    dt: float
    scheme: str


def _steps(value: float, dt: float, name: str) -> int:
    k = int(round(value / dt))
    if abs(value / dt - k) > 1e-6 * max(1.0, value / dt):
        raise ValueError(f"{name} = {value:g} s is not a whole number of steps of dt = {dt:g} s")
    return k


def step_response(system, bus: int, delta_p: float, *, at: float, duration: float,
                  window: float, dt: float, scheme: str = "rk4",
                  arrival_fraction: float = 0.1) -> StepResponse:
    """Integrate the nonlinear swing equations through a step loss of power at one bus.

    Parameters
    ----------
    system : gridnoise.dynamics.SwingSystem
        Grid, operating point θ⁰ (the initial state, θ̇ = 0), m and d.
    bus : int
        Node index of the disturbed bus.
    delta_p : float
        Power lost at ``bus`` from ``at`` on (pu; negative: power gained).
    at, duration, window : float
        Time of the step, total simulated time from t = 0, and window length (s); whole
        numbers of steps.
    dt : float
        Step (s).
    scheme : {"rk4", "ros34pw2"}
        Integration scheme of :func:`gridnoise.dynamics.propagate`.
    arrival_fraction : float
        Threshold of the arrival time, relative to each node's own largest |RoCoF|.

    Returns
    -------
    StepResponse

    Raises
    ------
    ValueError
        If a time is not a whole number of steps.
    gridnoise.dynamics.SimulationError
        If the grid loses synchrony.
    """
    n_at, n_end = _steps(at, dt, "at"), _steps(duration, dt, "duration")
    per_window = _steps(window, dt, "window")
    n_windows = (n_end - n_at) // per_window
    rocof, speed, initial = _integrate(system, bus, delta_p, n_at, n_end, dt, scheme)
    windows = rocof[: n_windows * per_window].reshape(n_windows, per_window, -1).max(axis=1)
    return StepResponse(
        window_start=np.arange(n_windows) * window,
        max_rocof=windows.astype(float),
        arrival_time=_arrival(rocof, arrival_fraction, dt),
        max_frequency_deviation=speed / (2.0 * math.pi),
        rocof_at_step=initial,
        dt=float(dt),
        scheme=str(scheme),
    )


def _integrate(system, bus: int, delta_p: float, n_at: int, n_end: int, dt: float, scheme: str):
    """|RoCoF| (steps n_at..n_end-1, N) as float32, max |θ̇| (N,), RoCoF at t = at⁺ (N,)."""
    from gridnoise.dynamics import propagate

    n = system.n_nodes
    inertial = system.second_order
    minv = np.where(inertial, 1.0 / np.where(inertial, system.inertia, 1.0), 0.0)
    i, j = system.edges.T

    def rocof_inertial(delta, omega, lost):  # eq:generators solved for the acceleration
        th = system.theta0 + delta
        flow = system.susceptance * np.sin(th[i] - th[j])
        net = system.power - np.bincount(i, flow, n) + np.bincount(j, flow, n)
        net[bus] -= lost
        return (net - system.damping * omega) * minv

    rocof = np.zeros((n_end - n_at, n), dtype=np.float32)
    speed = np.zeros(n)
    initial = np.full(n, np.nan)
    delta, omega, prev = np.zeros(n), np.zeros(n), np.zeros(n)
    forcing = np.zeros((1, 1, 1))
    fo = ~inertial
    for k in range(n_end):
        lost = delta_p if k >= n_at else 0.0
        if k >= n_at:
            a = rocof_inertial(delta, omega, lost)
            if k == n_at:
                initial[inertial] = a[inertial]
            rocof[k - n_at, inertial] = np.abs(a[inertial])
            speed[inertial] = np.maximum(speed[inertial], np.abs(omega[inertial]))
        forcing[0, 0, 0] = -lost
        d1, w1 = propagate(system, delta[:, None], omega[:, None], dt=dt, n_steps=1,
                           sources=[bus], forcing=forcing, dynamics="nonlinear", scheme=scheme)
        nxt, omega = d1[:, 0].copy(), w1[:, 0].copy()
        if k > n_at:  # central differences at first-order nodes, both sides after the step
            rocof[k - n_at, fo] = np.abs(nxt[fo] - 2.0 * delta[fo] + prev[fo]) / dt**2
            speed[fo] = np.maximum(speed[fo], np.abs(nxt[fo] - prev[fo]) / (2.0 * dt))
        prev, delta = delta, nxt
    if len(rocof) > 1:
        rocof[0, fo] = rocof[1, fo]
    return rocof, speed, initial


def _arrival(rocof: np.ndarray, fraction: float, dt: float) -> np.ndarray:
    peak = rocof.max(axis=0)
    reached = rocof >= fraction * peak[None, :]
    first = np.argmax(reached, axis=0).astype(float) * dt
    return np.where(peak > ARRIVAL_FLOOR * peak.max(), first, np.nan)


# --- the sweep job -------------------------------------------------------------------


def build_space(cfg: SweepConfig):
    """The parameter space of a disturbance sweep: the axis ``inertia`` only."""
    from gridnoise.job import inertia_axis
    from sweep import ParameterSpace

    return ParameterSpace([inertia_axis(cfg)], seed=cfg.seed)


def _resolve(cfg: SweepConfig, ctx, label: str):
    from gridnoise.dynamics import choose_scheme

    dist = cfg.disturbance
    return choose_scheme(ctx.system(label), dist.dt, dist.scheme)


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
