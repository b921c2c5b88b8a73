"""Benchmark of the sweep engine: client overhead per job, and speedup with workers.

Run ``python benchmarks/sweep.py`` (``--help`` for options). Prints

- the per-job overhead: wall time per job minus the job's own compute (divided
  among the workers), on >= 2,000 trivial jobs, with one job per task and with
  adaptive batching (target <= 20 ms per job), without and with per-job limits
  (each job in a child process of its worker thread); one chunk per job for comparison;
- the cost of the integrity check of a resume (every chunk read once), per chunk;
- the speedup of 2 workers over 1 on a CPU-bound sweep (target >= 1.8);
- dask's housekeeping: the CPU share of an idle cluster's 2 workers and of the client
  process (scheduler, nannies) with dask's defaults and with the settings of the workers
  a sweep with per-job limits starts (``sweep._cluster.connect``: no profiler, the event
  loop's tick every second). While a job runs in its child process the worker is idle
  like this, apart from the limits' wait loop.

Clusters are started before timing; each figure is the median of ``--repeats``
runs, each into a fresh store. Timings depend on how loaded the machine is.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
from distributed import Client, LocalCluster

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _machine import cpu  # noqa: E402

from sweep import Axis, JobLimits, ParameterSpace, read_runs, run_sweep  # noqa: E402
from sweep._cluster import connect  # noqa: E402
from sweep._integrity import verify_store  # noqa: E402
from sweep.testing import busy_job, trivial_job, trivial_template  # noqa: E402


def _space(n: int) -> ParameterSpace:
    rows = 50 if n % 50 == 0 else 1
    return ParameterSpace([Axis("a", list(range(n // rows))), Axis("b", list(range(rows)))], seed=1)


def _timed(
    client: Client, root: Path, n: int, job_fn=trivial_job, **options
) -> tuple[float, float]:
    """Wall time of one sweep (s) and the total of its jobs' own compute (s)."""
    store = Path(tempfile.mkdtemp(dir=root)) / "bench.zarr"
    start = time.perf_counter()
    result = run_sweep(_space(n), job_fn, store, trivial_template(), client=client, **options)
    wall = time.perf_counter() - start
    assert result.ok, result.summary()
    return wall, read_runs(store)[-1]["job_seconds_total"]


def overhead(client: Client, root: Path, n: int, repeats: int, n_workers: int, **options) -> str:
    per_job, walls = [], []
    for _ in range(repeats):
        wall, compute = _timed(client, root, n, **options)
        per_job.append((wall - compute / n_workers) / n)
        walls.append(wall / n)
    median = statistics.median(per_job)
    return (
        f"{median * 1e3:7.2f} ms/job  (runs: {', '.join(f'{x * 1e3:.2f}' for x in per_job)}; "
        f"wall {statistics.median(walls) * 1e3:.2f} ms/job)"
    )


def verification(client: Client, root: Path, n: int) -> str:
    """Time of :func:`sweep._integrity.verify_store` on a store of 4 jobs per chunk."""
    store = Path(tempfile.mkdtemp(dir=root)) / "verify.zarr"
    run_sweep(_space(n), trivial_job, store, trivial_template(), client=client, jobs_per_chunk=4)
    checks = [verify_store(store) for _ in range(3)]
    seconds = statistics.median(c.seconds for c in checks)
    chunks = checks[0].chunks_read
    return (
        f"{seconds * 1e3 / chunks:7.2f} ms/chunk  ({chunks} chunks of {n} jobs read in "
        f"{seconds:.2f} s; {seconds * 1e3 / n:.3f} ms/job)"
    )


def _iterations_for(seconds: float) -> int:
    start = time.perf_counter()
    busy_job({}, _space(50).job(0).seed, iterations=50)
    per_iteration = (time.perf_counter() - start) / 50
    return max(1, round(seconds / per_iteration))


def _cpu_seconds(proc: psutil.Process) -> float:
    times = proc.cpu_times()
    return times.user + times.system


@contextlib.contextmanager
def _defaults() -> Iterator[Client]:
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def housekeeping(seconds: float, profile: bool | None) -> str:
    """CPU shares of an idle 2-worker cluster over ``seconds``: dask's defaults (``profile``
    None) or :func:`sweep._cluster.connect`'s workers (with or without the profiler)."""
    me = psutil.Process()
    with _defaults() if profile is None else connect(workers=2, profile=profile) as client:
        client.run(lambda: None)
        pids = set(client.run(os.getpid).values())
        workers = [p for p in me.children(recursive=True) if p.pid in pids]
        time.sleep(2.0)  # let start-up settle
        before = [_cpu_seconds(p) for p in (me, *workers)]
        time.sleep(seconds)
        after = [_cpu_seconds(p) for p in (me, *workers)]
    share = [100.0 * (a - b) / seconds for a, b in zip(after, before, strict=True)]
    return f"workers {statistics.mean(share[1:]):.2f} % of a core each, client {share[0]:.2f} %"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2000, help="trivial jobs (default 2000)")
    parser.add_argument("--cpu-jobs", type=int, default=40, help="CPU-bound jobs (default 40)")
    parser.add_argument(
        "--job-seconds", type=float, default=0.1, help="compute per CPU-bound job (s, default 0.1)"
    )
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--idle-seconds", type=float, default=30.0, help="housekeeping window (s, default 30)"
    )
    args = parser.parse_args()
    print(f"CPU: {cpu()}")

    print(f"dask housekeeping, idle 2-worker cluster over {args.idle_seconds:g} s:")
    for label, profile in (
        ("dask defaults              ", None),
        ("sweep, profiler kept       ", True),
        ("sweep with job limits      ", False),
    ):
        print(f"  {label}", housekeeping(args.idle_seconds, profile))

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        with (
            LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
            ) as cluster,
            Client(cluster) as client,
        ):
            _timed(client, root, 50)  # warm-up: imports on the workers
            print(f"per-job overhead, {args.jobs} trivial jobs, 2 workers (target <= 20 ms):")
            print(
                "  one job per task   ",
                overhead(client, root, args.jobs, args.repeats, 2, batch_size=1),
            )
            print("  adaptive batching  ", overhead(client, root, args.jobs, args.repeats, 2))
            limits = JobLimits(job_seconds=3600.0, job_memory_fraction=0.8)
            _timed(client, root, 50, limits=limits)  # warm-up: start the job processes
            print(
                "  one job per task, with job limits (child process per worker thread)",
                overhead(client, root, args.jobs, args.repeats, 2, batch_size=1, limits=limits),
            )
            print(
                "  adaptive batching, with job limits",
                overhead(client, root, args.jobs, args.repeats, 2, limits=limits),
            )
            print("  resume verification", verification(client, root, args.jobs))
            n_small = min(args.jobs, 300)
            print(
                "  one chunk per job  ",
                overhead(client, root, n_small, 1, 2, batch_size=1, jobs_per_chunk=1),
                f"({n_small} jobs, for comparison)",
            )

        iterations = _iterations_for(args.job_seconds)
        job = functools.partial(busy_job, iterations=iterations)
        walls, computes = {}, {}
        for n_workers in (1, 2):
            with (
                LocalCluster(
                    n_workers=n_workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                ) as cluster,
                Client(cluster) as client,
            ):
                _timed(client, root, 2, job_fn=job)  # warm-up
                runs = [
                    _timed(client, root, args.cpu_jobs, job_fn=job) for _ in range(args.repeats)
                ]
            walls[n_workers] = statistics.median(w for w, _ in runs)
            computes[n_workers] = statistics.median(c for _, c in runs) / args.cpu_jobs
        print(
            f"speedup of 2 workers over 1, {args.cpu_jobs} CPU-bound jobs of "
            f"~{args.job_seconds:.2f} s (target >= 1.8):"
        )
        for n in (1, 2):
            print(
                f"  {n} worker(s): wall {walls[n]:.2f} s, compute per job {computes[n]:.3f} s "
                f"(medians of {args.repeats})"
            )
        print(
            f"  speedup {walls[1] / walls[2]:.2f}; a compute per job longer with 2 workers "
            "than with 1 means the cores were shared with other processes"
        )


if __name__ == "__main__":
    main()
