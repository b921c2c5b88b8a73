"""What runs on the workers: a batch of jobs, each isolated from the others' errors."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from ._errors import JobFailed
from ._layout import ResultSchema, extract_result
from ._limits import JobLimits, run_limited

__all__ = ["JobOutcome", "format_error", "run_batch", "run_one"]

#: Longest error message kept in the store (characters).
MAX_ERROR_CHARS = 2000

#: (flat position, arrays or None, error message or None, seconds spent); arrays and an
#: error together: a failed job's partial results (:class:`JobFailed`)
JobOutcome = tuple[int, dict[str, np.ndarray] | None, str | None, float]


def format_error(exc: BaseException) -> str:
    """``"ExceptionType: message"``, truncated to ``MAX_ERROR_CHARS``.

    Only the type and message are kept (no file paths or addresses), so that a
    deterministic failure gives the same text on every machine and rerun.
    """
    text = f"{type(exc).__name__}: {exc}"
    return text if len(text) <= MAX_ERROR_CHARS else text[: MAX_ERROR_CHARS - 3] + "..."


def _partial(exc: JobFailed, schema: ResultSchema) -> dict[str, np.ndarray] | None:
    try:
        return extract_result(exc.result, schema)
    except Exception:  # partial results that do not fit: keep the failure only
        return None


def run_one(
    job_fn: Callable[[dict[str, Any], np.random.SeedSequence], Any],
    schema: ResultSchema,
    params: dict[str, Any],
    seed: np.random.SeedSequence,
) -> tuple[dict[str, np.ndarray] | None, str | None]:
    """Run one job: ``(arrays, None)``, ``(partial arrays or None, error)`` if it failed.

    The one place that decides what a job's outcome is, in a worker thread or in
    the child process of :mod:`sweep._limits`.
    """
    try:
        return extract_result(job_fn(params, seed), schema), None
    except JobFailed as exc:  # failed, with the results it did compute
        return _partial(exc, schema), format_error(exc.error)
    except Exception as exc:  # a failing job is data, not a crash
        return None, format_error(exc)


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return "local"


def run_batch(
    job_fn: Callable[[dict[str, Any], np.random.SeedSequence], Any],
    schema: ResultSchema,
    jobs: Sequence[tuple[int, dict[str, Any], np.random.SeedSequence]],
    limits: JobLimits | None = None,
) -> tuple[list[JobOutcome], str]:
    """Run jobs one after the other, with BLAS pinned to one thread.

    With ``limits``, each job runs in this thread's child process and is stopped
    (the process killed) past its wall time or memory limit (:mod:`sweep._limits`).

    Parameters
    ----------
    job_fn : callable
        ``job_fn(params, seed) -> xarray.Dataset`` matching the template.
    schema : ResultSchema
        What each result must look like.
    jobs : sequence of (flat position, params, seed)
    limits : JobLimits, optional
        Per-job wall time and memory limits.

    Returns
    -------
    outcomes : list of JobOutcome
        One per job: its arrays (cast to the template's dtypes), or the error
        message if the job raised, returned something not matching the schema,
        or ran past a limit.
    worker : str
        Name of the worker that ran the batch.
    """
    outcomes: list[JobOutcome] = []
    if limits is not None:
        for flat, params, seed in jobs:
            start = time.perf_counter()
            arrays, error = run_limited(job_fn, schema, params, seed, limits)
            outcomes.append((flat, arrays, error, time.perf_counter() - start))
        return outcomes, _worker_name()
    with threadpool_limits(limits=1):
        for flat, params, seed in jobs:
            start = time.perf_counter()
            arrays, error = run_one(job_fn, schema, params, seed)
            outcomes.append((flat, arrays, error, time.perf_counter() - start))
    return outcomes, _worker_name()
