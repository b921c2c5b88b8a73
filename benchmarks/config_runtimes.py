"""How long the shipped small configs take end to end, written into their headers.

Run ``python benchmarks/config_runtimes.py`` (``--only quickstart fig1-small``: some of
them; ``--workers``: the local workers, default 2). Each config in ``configs/`` but the
full-size paper ones (``benchmarks/paper_runtimes.py`` extrapolates those) and the cluster
example is run as a user runs it: ``python -m gridnoise run CONFIG`` into a fresh store,
timed from the command's start to its exit, so the start-up (imports, the grid and its
operating point, the theory's set-up, the dask cluster, the workers' imports and grid)
is in. The kernels are compiled before timing (a first, untimed run into a throwaway
store; ``--no-warm-up`` skips it): a user's first run adds that once, and says so.

Each config's header then carries one line

    # runtime: ~75 s on 2 cores (AMD EPYC 9R45, 2026-12-25, load 3.1), of which ~30 s start-up

``~75 s``: the command's wall time; ``start-up``: that wall time less the jobs' own
seconds (the run record's) shared among the workers; ``load``: the one-minute load
average when the run began — on a shared machine other work inflates every figure, and
the line says so (``busy`` above one runnable process per worker). ``--check`` runs the configs and compares with their headers instead of
rewriting them: exit 1 if a measured time is more than ``--tolerance`` times (default 2)
off the stated one, either way, or a header has no runtime line.
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _machine import cpu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
#: Full-size paper configs (benchmarks/paper_runtimes.py) and configs that need a cluster.
SKIP = frozenset({"fig3", "fig4", "fig5", "fig6", "cluster-slurm"})
LINE = re.compile(r"^# runtime: ~(?P<wall>[\d.,]+) (?P<unit>s|min|h) on .*$", re.M)
_UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0}


def small_configs() -> list[str]:
    """The configs this script measures, by name."""
    return sorted(p.stem for p in CONFIGS.glob("*.yaml") if p.stem not in SKIP)


def _gridnoise(config: Path, store: Path, workers: int) -> float:
    """Wall seconds of ``gridnoise run`` on ``config`` into ``store`` (a fresh one)."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    }
    argv = [sys.executable, "-m", "gridnoise", "run", str(config), "-o", str(store)]
    start = time.perf_counter()
    done = subprocess.run(
        [*argv, "--workers", str(workers), "--no-progress", "-q"],
        env=env,
        cwd=store.parent,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    if done.returncode not in (0, 1):  # 1: some jobs failed, still a measured run
        raise SystemExit(f"{config.name}: gridnoise run failed:\n{done.stderr}")
    return wall


def measure(name: str, workers: int, tmp: Path, warm_up: bool = True) -> dict:
    """Run ``name`` after a first, untimed run (``warm_up``; always when numba's cache
    lacks the block kernels): its figures."""
    config = CONFIGS / f"{name}.yaml"
    if warm_up or _cold(config):  # a config's own first run compiles what it needs
        _gridnoise(config, tmp / f"{name}-warm-up.zarr", workers)
    load = os.getloadavg()[0]
    store = tmp / f"{name}.zarr"
    wall = _gridnoise(config, store, workers)
    seconds, jobs = _read_runs(store)
    share = seconds / max(1, min(workers, jobs))
    return {"name": name, "wall": wall, "startup": max(0.0, wall - share), "load": load}


def _cold(config: Path) -> bool:
    """True if the config's kernels are not in numba's cache (``gridnoise run`` would say)."""
    code = (
        "import sys; from gridnoise.jobs import kind_for, prepare_sweep; "
        "from gridnoise.dynamics import kernels_cached; p = prepare_sweep(sys.argv[1]); "
        "print(kernels_cached(kind_for(p.cfg).schemes(p.cfg, p.ctx)))"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code, str(config)], env=env, capture_output=True, text=True
    )
    return out.stdout.strip() == "False"


def _read_runs(store: Path) -> tuple[float, int]:
    import sweep

    last = sweep.read_runs(store)[-1]
    return float(last.get("job_seconds_total") or 0.0), int(last.get("computed") or 0)


def _rounded(seconds: float) -> str:
    """``~75 s``, ``~4.6 min``, ``~1.2 h``: two significant figures."""
    if seconds < 120:
        return f"~{seconds:.2g} s" if seconds < 10 else f"~{round(seconds):d} s"
    if seconds < 5400:
        return f"~{seconds / 60:.2g} min"
    return f"~{seconds / 3600:.2g} h"


def runtime_line(row: dict, workers: int) -> str:
    """The header's one line for a measurement."""
    model = cpu().split(",")[0]
    today = dt.date.today().isoformat()
    busy = ": busy, expect less on a quiet machine" if row["load"] > workers else ""
    return (
        f"# runtime: {_rounded(row['wall'])} on {workers} cores ({model}, {today}, load "
        f"{row['load']:.1f}{busy}), of which {_rounded(row['startup'])} start-up"
    )


def stated(text: str) -> float | None:
    """The wall seconds a header's runtime line states (None without one)."""
    m = LINE.search(text)
    return None if m is None else float(m["wall"].replace(",", "")) * _UNITS[m["unit"]]


def rewrite(path: Path, line: str) -> None:
    """Replace the header's runtime line, or add one after the header's first paragraph
    (the comment lines before the first bare ``#`` or the first line of YAML)."""
    text = path.read_text(encoding="utf-8")
    if LINE.search(text):
        text = LINE.sub(line, text, count=1)
    else:
        lines = text.splitlines(keepends=True)
        end = next(
            (k for k, s in enumerate(lines) if s.strip() == "#" or not s.startswith("#")),
            len(lines),
        )
        text = "".join([*lines[:end], line + "\n", *lines[end:]])
    path.write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="+", metavar="NAME", help="configs to run (default: all small)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--check", action="store_true", help="compare with the headers, rewrite none")
    p.add_argument("--tolerance", type=float, default=2.0, help="--check: allowed factor")
    p.add_argument(
        "--no-warm-up",
        action="store_true",
        help="time the first run (when the cache holds the config's kernels already)",
    )
    args = p.parse_args(argv)
    names = args.only or small_configs()
    unknown = sorted(set(names) - set(small_configs()))
    if unknown:
        p.error(
            f"not a small config: {', '.join(unknown)} (choose from {', '.join(small_configs())})"
        )
    print(f"machine: {cpu()}")
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            row = measure(name, args.workers, Path(tmp), warm_up=not args.no_warm_up)
            line = runtime_line(row, args.workers)
            path = CONFIGS / f"{name}.yaml"
            said = stated(path.read_text(encoding="utf-8"))
            verdict = ""
            if args.check:
                off = math.inf if said is None else max(row["wall"] / said, said / row["wall"])
                verdict = "ok" if off <= args.tolerance else f"OFF (stated {said} s)"
                bad += verdict != "ok"
            else:
                rewrite(path, line)
            print(f"{name:28s} {row['wall']:8.1f} s, start-up {row['startup']:6.1f} s  {verdict}")
            print(f"    {line}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
