"""Threads per job: the cores a local sweep with fewer jobs than workers would leave idle.

A local sweep starts one single-threaded worker process per core, the fastest way to
run many jobs. With fewer jobs to run than cores it starts one worker per job instead
and gives each job the cores of the workers it did not start: ``cores // jobs``
threads. The engine tells the job through the environment of its worker
(:data:`ENV`, inherited by the child processes of per-job limits) and the job reads
it with :func:`job_threads` to size thread pools of its own. BLAS stays on one thread:
a multithreaded BLAS sums in another order, and a job's bits would then depend on the
workers it ran beside (measured: the exact theory's flow kurtosis moved in its 15th
digit). Jobs are pure functions of their parameters and seed, so a job may use these
threads only where its results are bitwise the same at any thread count (as
``gridnoise``'s ensemble integration is). Schedulers and batch clusters give their
workers what their specs say: one thread.
"""

from __future__ import annotations

import os

__all__ = ["job_threads"]

#: Environment variable of the workers a local sweep starts: threads per job.
ENV = "SWEEP_JOB_THREADS"


def job_threads() -> int:
    """Threads the running job may use (1 outside a sweep, or on a remote worker).

    Examples
    --------
    >>> job_threads()
    1
    """
    try:
        value = int(os.environ.get(ENV, "1"))
    except ValueError:
        return 1
    return max(value, 1)


def local_layout(cores: int, pending: int) -> tuple[int, int]:
    """``(workers, threads per job)`` of a local cluster of ``cores`` for ``pending`` jobs.

    One single-threaded worker per core when there are at least as many jobs; else one
    worker per job, each job with the cores of the workers not started.

    Examples
    --------
    >>> local_layout(2, 24)
    (2, 1)
    >>> local_layout(2, 1)
    (1, 2)
    >>> local_layout(8, 3)
    (3, 2)
    """
    cores = max(int(cores), 1)
    if pending <= 0 or pending >= cores:
        return cores, 1
    return int(pending), cores // int(pending)
