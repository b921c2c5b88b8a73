"""The noise sweep job (kept for ``from gridnoise.job import ...``): see :mod:`gridnoise.jobs`.

A re-export of the noise job kind (:mod:`gridnoise.jobs.noise`) and the shared job context
(:mod:`gridnoise.jobs`); the disturbance kind is :mod:`gridnoise.jobs.disturbance`.
"""

from gridnoise.jobs import EXECUTION_KEYS, JobContext, context, inertia_axis, job_config_text
from gridnoise.jobs.noise import (
    GREEN,
    INT_FILL,
    MAX_COARSENING,
    PLACEMENT_COORDS,
    SIMULATED,
    THEORY,
    THEORY_TOL,
    build_space,
    draw_sources,
    job_template,
    noise_for,
    run_job,
    store_attrs,
    store_depends_on,
    validate_for_grid,
)

__all__ = [
    "JobContext",
    "context",
    "build_space",
    "job_template",
    "run_job",
    "validate_for_grid",
    "draw_sources",
    "inertia_axis",
    "noise_for",
    "store_attrs",
    "store_depends_on",
    "SIMULATED",
    "THEORY",
    "GREEN",
    "EXECUTION_KEYS",
    "job_config_text",
    "PLACEMENT_COORDS",
    "INT_FILL",
    "MAX_COARSENING",
    "THEORY_TOL",
]
