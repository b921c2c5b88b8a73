"""How long a large gridnoise sweep takes to plan: from the config to its first job submitted.

Run ``python benchmarks/planning_scale.py --tau0 100 --n-sources 12 --placements 1000``
(case118, theory only: ``tau0 × n_sources × placements`` jobs, ``n_sources ×
placements`` random placements). It times, in this one process (the client):

- ``prepare_sweep`` (config, grid, validation, cost bounds, space, template);
- ``run_sweep`` up to its first progress call, which comes right before the first
  submit: the store's skeleton, the space's fingerprint (every random placement drawn
  and hashed), the integrity check, the local cluster's start;
- up to the first finished job (the first submits and the first results);

the client's CPU time up to the first submit (less sensitive than the wall time to a
loaded machine), and its peak resident memory (RSS, sampled every 0.05 s; the local
cluster's scheduler runs in this process). It stops the sweep after the first results and removes
the store. ``--beyond-limits`` lifts :data:`sweep.MAX_JOBS` and :data:`sweep.MAX_DRAWS`
(which refuse such spaces up front) for the run. Timings depend on how loaded the
machine is.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _machine import cpu  # noqa: E402

from gridnoise.jobs import fingerprint, kind_for, prepare_sweep, store_attributes  # noqa: E402
from sweep import _planning, run_sweep  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "quickstart.yaml"


class _Stop(Exception):
    """Raised by the progress hook once the first results are in."""


class PeakRss:
    """The peak RSS (MB) of this process, sampled in a thread."""

    def __init__(self) -> None:
        self.process, self.peak, self._stop = psutil.Process(), 0.0, threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)
        self._thread.start()

    def _poll(self) -> None:
        while not self._stop.wait(0.05):
            self.peak = max(self.peak, self.process.memory_info().rss / 2**20)

    def now(self) -> float:
        mb = self.process.memory_info().rss / 2**20
        self.peak = max(self.peak, mb)
        return mb

    def close(self) -> None:
        self._stop.set()
        self._thread.join()


class Marks:
    """Progress hook: notes the first call (before the first submit) and the first result."""

    def __init__(self, start: float, cpu: float) -> None:
        self.start, self.cpu, self.first_call, self.first_result = start, cpu, None, None
        self.cpu_first_call = None

    def __call__(self, done: int, failed: int, total: int) -> None:
        now = time.perf_counter() - self.start
        if self.first_call is None:
            self.first_call, self.cpu_first_call = now, time.process_time() - self.cpu
        elif done + failed:
            self.first_result = now
            raise _Stop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tau0", type=int, default=100, help="values of noise.tau0")
    parser.add_argument("--n-sources", type=int, default=12, help="values of sources.n_sources")
    parser.add_argument("--placements", type=int, default=1000, help="sources.placements")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--beyond-limits",
        action="store_true",
        help="lift sweep.MAX_JOBS and sweep.MAX_DRAWS for this run (to measure past them)",
    )
    args = parser.parse_args()
    if args.beyond_limits:
        _planning.MAX_JOBS = _planning.MAX_DRAWS = 10**12
    tau0 = [round(0.5 + 0.01 * k, 2) for k in range(args.tau0)]
    overrides = [
        "simulation=false",
        "inertia=[{profile: homogeneous, m: 1.0, d: 0.5}]",
        f"noise.tau0={tau0}",
        f"sources.n_sources={list(range(1, args.n_sources + 1))}",
        f"sources.placements={args.placements}",
    ]
    rss = PeakRss()
    print(f"cpu: {cpu()}")
    start, cpu0 = time.perf_counter(), time.process_time()
    prepared = prepare_sweep(CONFIG, overrides)
    prepare = time.perf_counter() - start
    space, cfg = prepared.space, prepared.cfg
    print(
        f"space: {space.size:,} jobs, {space.draw_count:,} random placements; "
        f"prepare_sweep {prepare:.1f} s, RSS {rss.now():.0f} MB"
    )
    root = Path(tempfile.mkdtemp(prefix="planning-scale-"))
    marks = Marks(start, cpu0)
    try:
        run_sweep(
            space,
            prepared.job_fn,
            root / "plan.zarr",
            prepared.template,
            attrs=store_attributes(prepared),
            fingerprint=fingerprint(cfg),
            depends_on=kind_for(cfg).store_depends_on(cfg, prepared.template),
            workers=args.workers,
            progress=marks,
        )
    except _Stop:
        pass
    finally:
        shutil.rmtree(root, ignore_errors=True)
        rss.close()
    print(
        f"config to first submit: {marks.first_call:.1f} s "
        f"(this process's CPU time: {marks.cpu_first_call:.1f} s)"
    )
    print(f"config to first result: {marks.first_result:.1f} s")
    print(f"client peak RSS: {rss.peak:.0f} MB")


if __name__ == "__main__":
    main()
