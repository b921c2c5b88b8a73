"""The wave after an abrupt power loss (paper Fig. 1), kept for ``from gridnoise.disturbance import ...``.

A config with ``disturbance: {bus, delta_p, at, window, duration}`` instead of ``noise``
and ``sources`` runs one job per inertia profile (sweep axis ``inertia``): from the
operating point θ⁰ of `eq:powerflow`, the nonlinear swing equations (`eq:generators`)
are integrated with the injection of ``bus`` lowered by ΔP = ``delta_p`` MW / base MVA
from t = ``at`` on, and every node's rate of change of frequency (RoCoF, ∂²θ_i/∂t²,
rad/s², absolute: the system-wide frequency decline included) is observed at every step.

The physics (:func:`~gridnoise.dynamics.step_response`, :class:`~gridnoise.dynamics.StepResponse`,
how the RoCoF is evaluated) lives in :mod:`gridnoise.dynamics`; the sweep job (its space,
template, attributes, run) in :mod:`gridnoise.jobs.disturbance`. This module re-exports
both under their old names (``depends_on(template)`` is now
``gridnoise.jobs.disturbance.store_depends_on(cfg, template)``).
"""

from __future__ import annotations

from gridnoise.dynamics import ARRIVAL_FLOOR, StepResponse, step_response
from gridnoise.jobs.disturbance import (
    LAYOUT_VARIABLES,
    build_space,
    job_template,
    run_job,
    store_attrs,
    validate_for_grid,
)

__all__ = [
    "ARRIVAL_FLOOR",
    "StepResponse",
    "step_response",
    "build_space",
    "job_template",
    "run_job",
    "validate_for_grid",
    "store_attrs",
    "LAYOUT_VARIABLES",
]
