"""The wave after an abrupt power loss (paper Fig. 1): the step response of every node.

From the operating point θ⁰ of `eq:powerflow`, the nonlinear swing equations
(`eq:generators`) are integrated with the injection of one bus lowered by ΔP from t = ``at``
on, and every node's rate of change of frequency (RoCoF, ∂²θ_i/∂t², rad/s², absolute: the
system-wide frequency decline included) is observed at every step
(:func:`gridnoise.dynamics.integrate`: one kernel, no time-step loop in Python).

How the RoCoF is evaluated: at inertial nodes (m > 0) from the state, θ̈ = (P + δP −
Σ_j B_ij sin(θ_i − θ_j) − d θ̇)/m, exact at every step (including t = at⁺); at
first-order nodes (m = 0) by the central second difference of θ over the step, which
stays accurate where d is tiny (evaluating d/dt[(P − F)/d] from the state would amplify
the integrator's error by L_ii/d ~ 10⁸). First-order nodes get no sample at the step
itself (their θ̇ jumps there: a first-order disturbed bus has an impulse in θ̈); their
first sample is at ``at + dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._observe import PiecewiseForcing, SaveAt, integrate

__all__ = ["ARRIVAL_FLOOR", "StepResponse", "step_count", "step_response"]

#: A node whose largest |RoCoF| stays below this fraction of the largest over all nodes
#: has not been reached by the wave within the run (its arrival time is NaN): what is left
#: there is the operating point's residual mismatch (~1e-12 pu) and the wave's precursor.
ARRIVAL_FLOOR = 1e-6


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


def step_count(span: float, dt: float, name: str) -> int:
    """The number of steps of ``dt`` in ``span`` (s), which must be whole.

    Raises
    ------
    ValueError
        ``{name} = … s is not a whole number of steps of dt = … s``.

    Examples
    --------
    >>> step_count(0.5, 0.002, "window")
    250
    """
    k = int(round(span / dt))
    if abs(span / dt - k) > 1e-6 * max(1.0, span / dt):
        raise ValueError(f"{name} = {span:g} s is not a whole number of steps of dt = {dt:g} s")
    return k


def step_response(
    system,
    bus: int,
    delta_p: float,
    *,
    at: float,
    duration: float,
    window: float,
    dt: float,
    scheme: str = "rk4",
    arrival_fraction: float = 0.1,
) -> StepResponse:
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
        Integration scheme of :func:`gridnoise.dynamics.integrate`.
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
    n_at, n_end = step_count(at, dt, "at"), step_count(duration, dt, "duration")
    per_window = step_count(window, dt, "window")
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
    """|RoCoF| (steps n_at..n_end-1, N) as float32, max |θ̇| (N,), RoCoF at t = at⁺ (N,).

    Observed at steps n_at..n_end: at inertial nodes θ̈ and θ̇ from the state (the last
    step's unused), at first-order nodes δ, whose central differences give θ̈ and θ̇ at
    n_at + 1..n_end − 1.
    """
    n = system.n_nodes
    inertial = system.second_order
    fo = ~inertial
    minv = 1.0 / system.inertia[inertial]
    damp = system.damping[inertial]

    def parts(state):
        acc = (state.imbalance[:, inertial, 0] - damp * state.omega[:, inertial, 0]) * minv
        return acc, state.omega[:, inertial, 0], state.delta[:, fo, 0]

    zero = np.zeros((n, 1))
    sol = integrate(
        system,
        zero,
        zero,
        dt=dt,
        n_steps=n_end,
        scheme=scheme,
        sources=[bus],
        forcing=PiecewiseForcing.step(n_at, [[0.0]], [[-delta_p]]),
        saveat=SaveAt(steps=range(n_at, n_end + 1), fn=parts),
        dynamics="nonlinear",
    )
    acc, omega, delta = sol.ys
    rocof = np.zeros((n_end - n_at, n), dtype=np.float32)
    speed = np.zeros(n)
    initial = np.full(n, np.nan)
    initial[inertial] = acc[0]
    rocof[:, inertial] = np.abs(acc[:-1])
    speed[inertial] = np.abs(omega[:-1]).max(axis=0, initial=0.0)
    # central differences at first-order nodes, both sides after the step
    rocof[1:, fo] = np.abs(delta[2:] - 2.0 * delta[1:-1] + delta[:-2]) / dt**2
    speed[fo] = (np.abs(delta[2:] - delta[:-2]) / (2.0 * dt)).max(axis=0, initial=0.0)
    if len(rocof) > 1:
        rocof[0, fo] = rocof[1, fo]
    return rocof, speed, initial


def _arrival(rocof: np.ndarray, fraction: float, dt: float) -> np.ndarray:
    peak = rocof.max(axis=0)
    reached = rocof >= fraction * peak[None, :]
    first = np.argmax(reached, axis=0).astype(float) * dt
    return np.where(peak > ARRIVAL_FLOOR * peak.max(), first, np.nan)
