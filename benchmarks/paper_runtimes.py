"""How long the full-size paper configs take: measured per-step costs, extrapolated.

Run ``python benchmarks/paper_runtimes.py`` (``--only fig3 fig4``: some of them;
``--workers``: the local workers, default 2). Each full-size config in ``configs/`` is run
end to end by ``gridnoise run`` (grid, operating point, theory, integration, store) twice,
one run after the other, as a user runs it on ``--workers`` cores (a one-job config: one
worker, its integration on ``--workers`` threads), with every key as shipped except a
short ``simulation.duration`` and ``burn_in`` (``--durations``, simulated seconds; fig6
with fewer sources, below). The store's run record gives the wall time and every job's
seconds, and per job

    t_job(D) = a + b D        (D: simulated seconds, burn-in included)

so ``b`` is the measured cost of one simulated second (the integration, its noise and
its streaming statistics, at the step the per-job rule picks, which does not depend on
the duration) and ``a`` is the rest (grid, operating point, eigendecomposition and
theory). The full size is then

    wall ≈ wall(D2) + ceil(J / workers) · b · (D_full − D2)

for J jobs of equal length, and the CPU time J·a + J·b·D_full. Fig. 6 is Fig. 5's job
with 381 sources instead of one, and its theory is the largest term: it is run at
``--fig6-sources`` (default 8 and 24) sources, both at the shorter duration; the
per-source cost of the theory (the difference over the difference of sources; the
eigendecomposition is in both and cancels) is scaled to 381, and the cost per simulated
second is fig5's (the 381 sources' noise increments, 381 × 16 draws a step against the
scheme's four sparse solves over 10,661 states, are left out).

Everything is timed as a user would see it, one run per point (the runs take minutes,
and the configs are what is measured, not a kernel); the machine's load average is
printed beside each run, since other work on it slows every figure. The rates depend on
the machine: compare the end-to-end rate, N · R / (dt · b) node-steps per second, with
the kernel's that ``benchmarks/integrator.py`` prints in the same session.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import xarray as xr

from gridnoise.config import load_config

_spec = importlib.util.spec_from_file_location("_machine", Path(__file__).with_name("_machine.py"))
_machine = importlib.util.module_from_spec(_spec)  # by path, as the other benchmarks
_spec.loader.exec_module(_machine)
cpu = _machine.cpu

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
FULL = ("fig3", "fig4", "fig5", "fig6")
SINGLE_JOB = frozenset({"fig4", "fig5", "fig6"})  # one job each: one worker, on all its threads


@dataclass(frozen=True)
class Run:
    """One ``gridnoise run``: its overrides and what its run record says."""

    duration: float
    sources: int | None
    jobs: int
    wall: float
    job_total: float
    job_max: float
    load: float


def _command(
    config: Path, duration: float, burn_in: float, workers: int, store: Path, sources: int | None
) -> list[str]:
    cmd = [
        sys.executable,
        "-m",
        "gridnoise",
        "run",
        str(config),
        "-o",
        str(store),
        "--workers",
        str(workers),
        "--no-progress",
        "-q",
        "--overwrite",
        f"simulation.duration={duration:g}",
        f"simulation.burn_in={burn_in:g}",
    ]
    if sources is not None:
        cmd.append(f"sources.n_sources=[{sources}]")
    return cmd


def run_configs(
    config: Path, points: list[tuple[float, int | None]], burn_in: float, workers: int, out: Path
) -> list[Run]:
    """``gridnoise run`` on ``config`` at each (duration, sources); their run records.

    With ``workers`` = 1 the points run at once, one process each; otherwise one after
    another (a one-job config's job on ``workers`` threads).
    """
    stores = [out / f"{config.stem}-{d:g}-{s or 0}.zarr" for d, s in points]
    cmds = [
        _command(config, d, burn_in, workers, st, s)
        for (d, s), st in zip(points, stores, strict=True)
    ]
    load = os.getloadavg()[0]
    # the runs start in ``out``: ``python -m`` puts its working directory first on the
    # path, where benchmarks/sweep.py would shadow the sweep package
    if workers == 1:
        procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, cwd=out) for c in cmds]
        codes = [p.wait() for p in procs]
    else:
        codes = [subprocess.run(c, stdout=subprocess.DEVNULL, cwd=out).returncode for c in cmds]
    if any(codes):
        raise SystemExit(f"gridnoise run failed (exit codes {codes}) for {config.name}")
    runs = []
    for (d, s), st in zip(points, stores, strict=True):
        rec = xr.open_zarr(st, group="_sweep").attrs["runs"][-1]
        runs.append(
            Run(
                d,
                s,
                int(rec["computed"]),
                float(rec["wall_seconds"]),
                float(rec["job_seconds_total"]),
                float(rec["job_seconds_max"]),
                load,
            )
        )
    return runs


def show(name: str, r: Run) -> None:
    src = f", {r.sources} sources" if r.sources else ""
    print(
        f"  {name}: duration {r.duration:g} s{src}: wall {r.wall:7.1f} s, jobs {r.jobs}, "
        f"job seconds total {r.job_total:8.1f}, longest {r.job_max:7.1f} (load {r.load:.1f})"
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=list(FULL), choices=FULL)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--durations",
        type=float,
        nargs=2,
        default=(40.0, 120.0),
        help="the two short durations, simulated seconds (default 40 120)",
    )
    ap.add_argument("--burn-in", type=float, default=10.0)
    ap.add_argument("--fig6-sources", type=int, nargs=2, default=(8, 24))
    args = ap.parse_args(argv)
    d1, d2 = args.durations
    print(f"machine: {cpu()}; {args.workers} workers; durations {d1:g} s and {d2:g} s")
    if "fig6" in args.only and "fig5" not in args.only:
        ap.error("fig6 takes its cost per simulated second from fig5: add fig5 to --only")
    steps: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="gn-runtimes-") as tmp:
        out = Path(tmp)
        for name in args.only:
            path = CONFIGS / f"{name}.yaml"
            cfg, _ = load_config(path)
            full = cfg.simulation.duration
            print(f"{name}: full duration {full:g} s (burn-in {cfg.simulation.burn_in:g} s)")
            t0 = time.perf_counter()
            single = name in SINGLE_JOB  # one job: one worker, --workers threads
            workers = args.workers
            if name == "fig6":  # the same job as fig5's but for its sources: two counts
                s1, s2 = args.fig6_sources
                r1, r2 = run_configs(path, [(d1, s1), (d1, s2)], args.burn_in, workers, out)
            else:
                r1, r2 = run_configs(path, [(d1, None), (d2, None)], args.burn_in, workers, out)
            show(name, r1)
            show(name, r2)
            if single and r1.jobs != 1:
                raise SystemExit(f"{name}: {r1.jobs} jobs, expected one")
            jobs = r2.jobs
            rounds = 1 if single else math.ceil(jobs / workers)
            if name == "fig6":
                b = steps["fig5"]
                per_source = (r2.job_total - r1.job_total) / (s2 - s1)
                n_full = int(cfg.sources.n_sources[0])
                a = r1.job_total + per_source * (n_full - s1) - b * d1
                wall = r1.wall + per_source * (n_full - s1) + b * (full - d1)
                how = (
                    f"theory {per_source:.2f} s per source ({n_full} sources: "
                    f"{per_source * n_full / 3600:.2f} h), fig5's cost per simulated second"
                )
            else:
                b = (r2.job_total - r1.job_total) / (d2 - d1) / jobs  # s per simulated s, job
                a = r2.job_total / jobs - b * d2
                wall = r2.wall + rounds * b * (full - d2)
                how = f"fixed {a:.1f} s per job"
            steps[name] = b
            cpu_s = jobs * (a + b * full)
            print(
                f"  {name}: {b:.3f} s per simulated second per job "
                f"({b * full / 3600:.2f} h per job at full size); {how}"
            )
            print(
                f"  {name}: full size ≈ {wall / 3600:.2f} h wall on {workers} core(s) "
                f"({'one worker, ' + str(workers) + ' thread(s)' if single else str(workers) + ' workers'}), "
                f"{cpu_s / 3600:.2f} h of job time (measured in {time.perf_counter() - t0:.0f} s)"
            )


if __name__ == "__main__":
    main()
