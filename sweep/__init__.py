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
- ``done`` and ``failed`` (bool) over the space dims, and the coordinate ``error`` (str,
  the failed jobs' messages; a coordinate so that ``ds.where(ds.done)`` masks the numbers
  only); a job that raises :class:`JobFailed` is failed and keeps the results it carries;
- dataset attrs: the caller's ``attrs`` plus ``sweep_fingerprint``,
  ``sweep_config_fingerprint``, ``sweep_root_seed``, ``sweep_space``,
  ``sweep_created``, ``sweep_versions``, ...;
- run records (wall times, workers) in the attributes of the ``_sweep`` group
  (``xarray.open_zarr(store, group="_sweep").attrs["runs"]``);
- a manifest ``_sweep/manifest.json``: checksums of every metadata document, coordinate
  chunk and mask chunk, written last; a resume verifies it first, rebuilds what the
  sweep's definition determines, re-derives the masks from the data where they do not
  match, and refuses a store whose identity cannot be told (:func:`check_store` checks
  alone); ``sweep_inputs``: the SHA-256 of the files the jobs read (``inputs=``), a
  resume with one edited is refused.
"""

from ._check import StoreCheck, check_store
from ._cluster import JOBQUEUE_KINDS, check_jobqueue_spec, make_jobqueue_cluster
from ._driver import SweepResult, run_sweep
from ._errors import (
    DifferentSweepError,
    InputChangedError,
    JobFailed,
    StoreDamagedError,
    StoreLockedError,
    StoreMismatchError,
    SweepError,
    SweepInterrupted,
    TemplateError,
)
from ._layout import ResultSchema, VariableSpec, choose_chunks, extract_result, make_schema
from ._limits import JobLimits
from ._lock import lock_path
from ._planning import MAX_DRAWS, MAX_JOBS, SpaceTooLargeError, check_plannable
from ._progress import ProgressHook, TqdmProgress
from ._space import Axis, Job, ParameterSpace, RandomAxis
from ._store import read_runs
from ._summary import AxisSummary, StoreSummary, open_store, summarize_store
from ._threads import job_threads

__all__ = [
    "JOBQUEUE_KINDS",
    "MAX_DRAWS",
    "MAX_JOBS",
    "Axis",
    "DifferentSweepError",
    "AxisSummary",
    "InputChangedError",
    "Job",
    "JobLimits",
    "lock_path",
    "JobFailed",
    "ParameterSpace",
    "ProgressHook",
    "RandomAxis",
    "StoreCheck",
    "StoreDamagedError",
    "ResultSchema",
    "SpaceTooLargeError",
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
    "check_plannable",
    "check_store",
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
