"""Domain-agnostic parameter sweeps on dask.distributed, streamed into Zarr stores.

A :class:`ParameterSpace` of named axes defines the jobs; :func:`run_sweep`
runs a job function on every point (on a local cluster, an existing scheduler
or a batch-system cluster) and writes the results into one labelled, resumable
Zarr (v3) store that opens with plain ``xarray.open_zarr``.

Store contract
--------------
- one dimension per axis, with a coordinate holding the axis labels (random
  axes: the draw index; strings as fixed-width ``str``) and ``units``/``long_name``
  attributes, and any non-dimension coordinates the axis declares (``Axis(coords=...)``);
- every template variable over the space dims it depends on, then its own dims;
  cells of jobs not done hold the fill value (NaN for floats);
- ``done`` and ``failed`` (bool) and ``error`` (str) over the space dims; a job
  that raises :class:`JobFailed` is failed and keeps the results it carries;
- dataset attrs: the caller's ``attrs`` plus ``sweep_fingerprint``,
  ``sweep_config_fingerprint``, ``sweep_root_seed``, ``sweep_space``,
  ``sweep_created``, ``sweep_versions``, ...;
- run records (wall times, workers) in the attributes of the ``_sweep`` group
  (``xarray.open_zarr(store, group="_sweep").attrs["runs"]``).
"""

from ._cluster import JOBQUEUE_KINDS, check_jobqueue_spec, make_jobqueue_cluster
from ._driver import SweepResult, run_sweep
from ._errors import (
    DifferentSweepError,
    JobFailed,
    StoreLockedError,
    StoreMismatchError,
    SweepError,
    SweepInterrupted,
    TemplateError,
)
from ._layout import ResultSchema, VariableSpec, choose_chunks, extract_result, make_schema
from ._limits import JobLimits
from ._lock import lock_path
from ._progress import ProgressHook, TqdmProgress
from ._space import Axis, Job, ParameterSpace, RandomAxis
from ._store import read_runs
from ._summary import AxisSummary, StoreSummary, open_store, summarize_store
from ._threads import job_threads

__all__ = [
    "JOBQUEUE_KINDS",
    "Axis",
    "DifferentSweepError",
    "AxisSummary",
    "Job",
    "JobLimits",
    "lock_path",
    "JobFailed",
    "ParameterSpace",
    "ProgressHook",
    "RandomAxis",
    "ResultSchema",
    "StoreLockedError",
    "StoreMismatchError",
    "StoreSummary",
    "SweepError",
    "SweepInterrupted",
    "SweepResult",
    "TemplateError",
    "TqdmProgress",
    "VariableSpec",
    "check_jobqueue_spec",
    "choose_chunks",
    "extract_result",
    "job_threads",
    "make_jobqueue_cluster",
    "make_schema",
    "open_store",
    "read_runs",
    "run_sweep",
    "summarize_store",
]
