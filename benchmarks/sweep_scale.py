"""Scale benchmark of the sweep engine: many trivial jobs of a few KB each on 2 workers.

Run ``python benchmarks/sweep_scale.py`` (``--jobs 100000`` by default, ``--help`` for
options). The engine alone (``sweep/``, no gridnoise physics): each job returns 4 KB (512
float64) and a scalar. Prints

- the CPU it ran on;
- the client's resident memory (RSS) when 1k, 10k and 100k jobs are done, and its growth
  from 1k to the end (target <= 200 MB from 1k to 100k jobs);
- the per-job overhead with adaptive batching: wall time per job minus the jobs' own
  compute divided among the workers (target <= 1 ms/job);
- the store's file count, the number of chunks per variable (target: at most one file per
  chunk per variable) and the size of its metadata.

The LocalCluster is started by the sweep, inside the timing. Timings depend on how loaded the machine is.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil
import xarray as xr

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _machine import cpu  # noqa: E402

from sweep import Axis, ParameterSpace, read_runs, run_sweep  # noqa: E402

N_VALUES = 512  # 4 KB of float64 per job
MARKS = (1_000, 10_000, 100_000, 1_000_000)


def template() -> xr.Dataset:
    """One job's result: a 4 KB profile and a scalar."""
    return xr.Dataset(
        {"profile": ("item", np.zeros(N_VALUES)), "value": ((), 0.0)},
        coords={"item": np.arange(N_VALUES)},
    )


def job(params, seed) -> dict[str, np.ndarray | float]:
    """A trivial job: a few KB of random numbers from its own stream."""
    rng = np.random.default_rng(seed)
    return {"profile": rng.random(N_VALUES), "value": float(params["a"] + params["b"])}


class RssAtMarks:
    """Progress hook that notes the client's RSS (MB) when the done count passes a mark."""

    def __init__(self, total: int) -> None:
        self.process = psutil.Process()
        self.marks = [m for m in MARKS if m <= total] + ([total] if total not in MARKS else [])
        self.rss: dict[int, float] = {}
        self.peak = 0.0

    def __call__(self, done: int, failed: int, total: int) -> None:
        mb = self.process.memory_info().rss / 2**20
        self.peak = max(self.peak, mb)
        for mark in self.marks:
            if done >= mark and mark not in self.rss:
                self.rss[mark] = mb


def store_files(store: Path) -> tuple[int, int, dict[str, int]]:
    """Files in the store, bytes of its metadata (zarr.json), and files per variable."""
    files = [p for p in store.rglob("*") if p.is_file()]
    meta = sum(p.stat().st_size for p in files if p.name == "zarr.json")
    per_var = {
        d.name: sum(1 for p in d.rglob("*") if p.is_file() and p.name != "zarr.json")
        for d in store.iterdir()
        if d.is_dir() and not d.name.startswith("_")
    }
    return len(files), meta, per_var


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=100_000, help="jobs (multiple of 100)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    n = args.jobs
    space = ParameterSpace([Axis("a", list(range(n // 100))), Axis("b", list(range(100)))], seed=3)
    print(f"cpu: {cpu()}")
    print(f"jobs: {n:,} ({N_VALUES * 8 / 1024:.0f} KB each), workers: {args.workers}")
    root = Path(tempfile.mkdtemp(prefix="sweep-scale-"))
    store = root / "scale.zarr"
    hook = RssAtMarks(n)
    before = hook.process.memory_info().rss / 2**20
    start = time.perf_counter()
    # as users run it: run_sweep starts (and times) its own LocalCluster
    result = run_sweep(space, job, store, template(), workers=args.workers, progress=hook)
    wall = time.perf_counter() - start
    assert result.ok, result.summary()
    run = read_runs(store)[-1]
    compute = run["job_seconds_total"]
    print(f"wall: {wall:.1f} s, jobs' own compute: {compute:.1f} s")
    print(
        f"per-job overhead (batched): {(wall - compute / args.workers) / n * 1e3:.3f} ms/job; "
        f"batch sizes: {run['batch_sizes']}"
    )
    print(f"client RSS before the sweep (and its scheduler): {before:.0f} MB")
    for mark, mb in sorted(hook.rss.items()):
        print(f"client RSS at {mark:>9,} jobs done: {mb:.0f} MB")
    first = min(hook.rss)
    print(
        f"client RSS growth from {first:,} to {n:,} jobs: {hook.rss[max(hook.rss)] - hook.rss[first]:.0f} MB "
        f"(peak {hook.peak:.0f} MB)"
    )
    count, meta, per_var = store_files(store)
    chunks = {
        v: int(np.prod([len(c) for c in xr.open_zarr(store)[v].chunks]))
        for v in per_var
        if v in xr.open_zarr(store).variables and xr.open_zarr(store)[v].chunks
    }
    print(
        f"store: {count:,} files, metadata (zarr.json) {meta / 1024:.1f} KB, "
        f"{sum(p.stat().st_size for p in store.rglob('*') if p.is_file()) / 2**20:.1f} MB in all"
    )
    for v in sorted(per_var):
        print(f"  {v}: {per_var[v]} files, {chunks.get(v, '-')} chunks")
    shutil.rmtree(root)


if __name__ == "__main__":
    main()
