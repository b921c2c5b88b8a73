"""Sweep job kinds and the pipeline from a config to what the sweep engine runs.

Data flow: config → :func:`prepare_sweep` (one parse, validation against the grid, the
kind chosen once by :func:`kind_for`) → the kind's parameter space and result template →
``run_job(params, seed)`` per job (pure functions of their parameters and seed) → per-job
datasets matching the template (:mod:`gridnoise.contract`) → one Zarr store
(:func:`sweep.run_sweep`).

Kinds (one module each, each a :class:`JobKind`):

- :mod:`gridnoise.jobs.noise` — stochastic feed-in: ``inertia × tau0 × n_sources ×
  placement``, simulation and exact theory;
- :mod:`gridnoise.jobs.disturbance` — the wave after a step loss of power: ``inertia``.
"""

from gridnoise.jobs import disturbance, noise
from gridnoise.jobs._context import (
    EXECUTION_KEYS,
    PLACEMENT_RULE,
    JobContext,
    build_context,
    context,
    inertia_axis,
    job_config,
    job_config_text,
)
from gridnoise.jobs._costs import (
    MAX_HOST_MEMORY,
    NODE_STEPS_PER_SECOND,
    JobCost,
    check_job_cost,
    check_space,
    worker_memory,
)
from gridnoise.jobs._kind import JobKind, kind_for
from gridnoise.jobs._prepare import (
    PreparedSweep,
    fingerprint,
    input_files,
    prepare_sweep,
    repeat_warnings,
    result_keys,
    store_attributes,
    stored_placement_rule,
    versions,
)
from gridnoise.jobs._samples import SampleBudget, sample_budgets

__all__ = [
    "EXECUTION_KEYS",
    "MAX_HOST_MEMORY",
    "NODE_STEPS_PER_SECOND",
    "PLACEMENT_RULE",
    "JobContext",
    "JobCost",
    "JobKind",
    "PreparedSweep",
    "SampleBudget",
    "build_context",
    "check_job_cost",
    "check_space",
    "context",
    "disturbance",
    "fingerprint",
    "inertia_axis",
    "input_files",
    "job_config",
    "job_config_text",
    "kind_for",
    "noise",
    "prepare_sweep",
    "repeat_warnings",
    "result_keys",
    "sample_budgets",
    "store_attributes",
    "stored_placement_rule",
    "versions",
    "worker_memory",
]
