"""Ensemble integrator of the swing equations under feed-in noise (paper `eq:generators`).

- :class:`SwingSystem` — grid, operating point, inertia m and damping d as arrays;
- :func:`simulate` — R realisations, streaming statistics, histograms, series;
- :func:`propagate` — deterministic integration of given states (tests, transients);
- :func:`integrate`, :class:`SaveAt`, :class:`PiecewiseForcing` — a deterministic run
  observed at chosen steps by functions of the state, one kernel per run;
- :func:`step_response` — the wave after a step loss of power (paper Fig. 1);
- :func:`rk4_stability_limit`, :func:`max_stable_dt`, :func:`default_timestep`,
  :func:`choose_scheme` — time scales, stability and the per-job scheme rule;
- :func:`kernels_cached`, :func:`compile_seconds` — whether numba's cache holds a
  scheme's kernels, and about how long compiling them takes;
- :class:`SimulationError` — a run lost synchrony (or blew up).

Schemes: classical RK4 (explicit, the paper's) and ROS34PW2 (linearly implicit
Rosenbrock-W, L-stable, for stiff grids); both hold the step average of the noise
over each step.
"""

from ._compiled import compile_seconds, kernels_cached
from ._disturbance import ARRIVAL_FLOOR, StepResponse, step_count, step_response
from ._errors import SimulationError
from ._observe import ObservedState, PiecewiseForcing, SaveAt, Solution, integrate
from ._result import SimulationResult
from ._simulate import propagate, simulate
from ._system import SwingSystem
from ._timestep import (
    Dynamics,
    Scheme,
    UnstableStepError,
    accuracy_timestep,
    check_stable_dt,
    choose_scheme,
    default_timestep,
    largest_accuracy_step,
    max_stable_dt,
    oscillation_timestep,
    rk4_stability_limit,
    shortest_oscillation,
    slowest_relaxation,
    whole_step,
)

__all__ = [
    "ARRIVAL_FLOOR",
    "Dynamics",
    "ObservedState",
    "PiecewiseForcing",
    "SaveAt",
    "Solution",
    "Scheme",
    "SimulationError",
    "SimulationResult",
    "StepResponse",
    "SwingSystem",
    "UnstableStepError",
    "accuracy_timestep",
    "check_stable_dt",
    "choose_scheme",
    "compile_seconds",
    "default_timestep",
    "largest_accuracy_step",
    "integrate",
    "kernels_cached",
    "max_stable_dt",
    "oscillation_timestep",
    "propagate",
    "rk4_stability_limit",
    "shortest_oscillation",
    "simulate",
    "slowest_relaxation",
    "step_count",
    "step_response",
    "whole_step",
]
