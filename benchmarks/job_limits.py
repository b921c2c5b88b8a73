"""What stopping a job past its limits costs a sweep: runaways against a calm sweep.

Run ``python benchmarks/job_limits.py``. The example sweep of :mod:`sweep.testing` (24
jobs, 2 workers of a LocalCluster started before timing) runs under per-job limits three
ways: calm (no runaway), with a third of its jobs looping past ``job_seconds = 1.5 s``,
and with a third growing past ``job_memory = 600 MiB``. Printed: each wall time, and the
extra seconds per runaway over the calm sweep (the limit itself, noticing it, killing the
job's process and starting the next one's). ``tests/test_store_guarantees.py`` checks
what happens to such jobs; this measures how long it takes, which depends on the load.
"""

from __future__ import annotations

import functools
import os
import sys
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _machine import cpu  # noqa: E402

from sweep import JobLimits  # noqa: E402
from sweep.testing import example_job, example_space, run_example  # noqa: E402

RUNAWAY_SCALE = 2.0  # the example jobs with this scale (a third of them) run away


def _timed(store: Path, address: str, limits: JobLimits, runaway: str | None) -> float:
    job = (
        example_job
        if runaway is None
        else functools.partial(example_job, runaway=(RUNAWAY_SCALE, runaway))
    )
    start = time.perf_counter()
    run_example(store, job, scheduler=address, limits=limits)
    return time.perf_counter() - start


def main() -> None:
    n_runaways = example_space().size // 3
    print(f"machine: {cpu()}; load average {os.getloadavg()[0]:.1f} at the start")
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as cluster,
        Client(cluster),
        tempfile.TemporaryDirectory() as tmp,
    ):
        address = cluster.scheduler_address
        rows = [
            ("calm", JobLimits(job_seconds=1.5), None),
            ("time runaways", JobLimits(job_seconds=1.5), "cpu"),
            ("memory runaways", JobLimits(job_memory=600 * 2**20), "memory"),
        ]
        calm = None
        for k, (name, limits, runaway) in enumerate(rows):
            wall = _timed(Path(tmp) / f"s{k}.zarr", address, limits, runaway)
            calm = wall if calm is None else calm
            extra = "" if runaway is None else f", {(wall - calm) / n_runaways:.1f} s per runaway"
            print(f"{name:16s} {wall:6.1f} s{extra}")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
