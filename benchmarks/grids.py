"""Foundation timings: load + prepare + operating point per shipped grid, and `gridnoise grids`.

Run: ``python benchmarks/grids.py``. Each figure is the median of ``--repeats`` fresh
subprocesses (imports included, as a user pays them). Targets (issue 2): pegase9241 under
10 s; ``gridnoise grids`` under 3 s.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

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
    a = p.parse_args()
    cli = [sys.executable, "-m", "gridnoise.cli", "grids"]
    t_cli = statistics.median(_time(cli) for _ in range(a.repeats))
    print(f"gridnoise grids: median {t_cli:.2f} s wall (target < 3 s)")
    for name in a.grids:
        walls = [_time([sys.executable, "-c", _LOAD.format(name=name)]) for _ in range(a.repeats)]
        out = subprocess.run([sys.executable, "-c", _LOAD.format(name=name)], check=True,
                             capture_output=True, text=True).stdout.split()
        print(f"{name:11s} load+prepare+operating point: median {statistics.median(walls):.2f} s "
              f"wall per process (in-process {float(out[0]):.2f} s; {out[1]} buses, "
              f"Newton {out[2]} iterations)" + ("  target < 10 s" if name == "pegase9241" else ""))


if __name__ == "__main__":
    main()
