"""Foundation timings: load + prepare + operating point per shipped grid, and `gridnoise grids`.

Run: ``python benchmarks/grids.py``. Each figure is the median of ``--repeats`` fresh
subprocesses (imports included, as a user pays them). Targets (issue 2): pegase9241 under
10 s; ``gridnoise grids`` under 3 s.

Last, the per-job cost of the placement variables (resistance distance to the sources and
the long-τ0 responses G̃1 behind ``participation_number``) on ``--placement-grid``: with
a fresh factorisation per job, and with the per-worker :class:`LaplacianSolver` the jobs
use (median of ``--repeats``; the solver's one-off set-up is printed too).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np
from _machine import cpu  # noqa: E402

_LOAD = (
    "import time; t=time.perf_counter();"
    "from gridnoise.grids import load_grid;"
    "from gridnoise.operating_point import solve_operating_point;"
    "g=load_grid({name!r}); op=solve_operating_point(g);"
    "print(time.perf_counter()-t, g.n_buses, op.iterations)"
)


def _time(cmd: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--grids", nargs="*", default=["case118", "gb", "pegase2869", "pegase9241"])
    p.add_argument("--placement-grid", default="pegase9241")
    p.add_argument("--sources", type=int, default=16)
    a = p.parse_args()
    print(f"CPU: {cpu()}")
    cli = [sys.executable, "-m", "gridnoise", "grids"]
    t_cli = statistics.median(_time(cli) for _ in range(a.repeats))
    print(f"gridnoise grids: median {t_cli:.2f} s wall (target < 3 s)")
    for name in a.grids:
        walls = [_time([sys.executable, "-c", _LOAD.format(name=name)]) for _ in range(a.repeats)]
        out = subprocess.run(
            [sys.executable, "-c", _LOAD.format(name=name)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.split()
        print(
            f"{name:11s} load+prepare+operating point: median {statistics.median(walls):.2f} s "
            f"wall per process (in-process {float(out[0]):.2f} s; {out[1]} buses, "
            f"Newton {out[2]} iterations)" + ("  target < 10 s" if name == "pegase9241" else "")
        )
    _placement(a.placement_grid, a.sources, a.repeats)


def _placement(name: str, n_sources: int, repeats: int) -> None:
    from gridnoise.grids import load_grid
    from gridnoise.network import LaplacianSolver, resistance_distance
    from gridnoise.operating_point import solve_operating_point
    from gridnoise.theory import damped_green_function

    grid = load_grid(name)
    lap = solve_operating_point(grid).laplacian
    src = np.random.default_rng(0).choice(grid.n_buses, n_sources, replace=False)
    d = np.full(grid.n_buses, 0.5)

    def fresh():
        resistance_distance(lap, src).min(axis=0)
        damped_green_function(lap, d, src)

    t = time.perf_counter()
    solver = LaplacianSolver(lap)
    _ = solver.diagonal  # computed once, then kept
    setup = time.perf_counter() - t

    def cached():
        solver.resistance_rows(src).min(axis=0)
        damped_green_function(lap, d, src, solve=solver.apply)

    def median_time(fn):
        walls = []
        for _ in range(repeats):
            t = time.perf_counter()
            fn()
            walls.append(time.perf_counter() - t)
        return statistics.median(walls)

    t_fresh, t_cached = median_time(fresh), median_time(cached)
    print(
        f"{name} placement variables, {n_sources} sources: {t_fresh:.3f} s per job with a "
        f"fresh factorisation, {t_cached:.4f} s with the cached solver "
        f"({t_fresh / t_cached:.0f}x; solver set-up {setup:.2f} s once per worker)"
    )


if __name__ == "__main__":
    main()
