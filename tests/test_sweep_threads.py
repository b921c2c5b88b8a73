"""Threads per job: a local sweep with fewer jobs than cores gives each job the idle cores.

Real LocalCluster processes (the engine's own), with and without per-job limits (the
jobs then run in child processes of the workers): a job learns its threads from
:func:`sweep.job_threads`, its BLAS pools stay on one thread (a threaded BLAS changes
the bits), and the run record says how many workers ran and with how many threads each
job.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sweep import Axis, JobLimits, ParameterSpace, job_threads, read_runs, run_sweep
from sweep._threads import local_layout
from sweep.testing import threads_job, threads_template


def _sweep(tmp_path, n_jobs, workers, limits=None):
    space = ParameterSpace([Axis("k", list(range(n_jobs)))], seed=3)
    store = tmp_path / f"threads-{n_jobs}-{workers}-{limits is not None}.zarr"
    result = run_sweep(
        space, threads_job, store, threads_template(), workers=workers, limits=limits
    )
    assert result.ok
    return xr.open_zarr(store).load(), read_runs(store)[-1]["placement"]


@pytest.mark.parametrize("limits", [None, JobLimits(job_seconds=120.0)])
def test_one_job_on_two_cores_gets_both(tmp_path, limits):
    ds, placement = _sweep(tmp_path, 1, 2, limits)
    assert ds["threads"].values.tolist() == [2.0]
    assert ds["blas_threads"].values.tolist() == [1.0]  # numpy's BLAS: the same bits
    assert placement["workers"] == 1 and placement["threads_per_job"] == 2


def test_as_many_jobs_as_cores_run_single_threaded_on_a_worker_per_core(tmp_path):
    ds, placement = _sweep(tmp_path, 3, 2)
    assert np.all(ds["threads"].values == 1.0)
    assert np.all(ds["blas_threads"].values == 1.0)
    assert placement["workers"] == 2 and placement["threads_per_job"] == 1


def test_layout_splits_the_cores_among_fewer_jobs():
    assert local_layout(2, 24) == (2, 1)
    assert local_layout(2, 2) == (2, 1)
    assert local_layout(2, 1) == (1, 2)
    assert local_layout(16, 3) == (3, 5)
    assert local_layout(4, 0) == (4, 1)


def test_outside_a_sweep_a_job_has_one_thread(monkeypatch):
    assert job_threads() == 1
    monkeypatch.setenv("SWEEP_JOB_THREADS", "3")
    assert job_threads() == 3
    monkeypatch.setenv("SWEEP_JOB_THREADS", "bad")
    assert job_threads() == 1
