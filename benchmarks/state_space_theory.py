"""Cost of the exact theory per source with the realistic profile (state-space modes).

Run ``python benchmarks/state_space_theory.py pegase1354 pegase2869`` (any grids). Per
grid, with the ``realistic`` inertia profile (first-order load buses, so the general
state-space route of :func:`gridnoise.theory.stationary_cumulants`), Fig. 5's and 6's
noise (σ = 0.1, a3 = 1.5, a4 = 4, τ0 = 300 s) and the jobs' accuracy (``tol`` 1e-6),
BLAS on one thread, one run each:

- the dense eigendecomposition (:func:`gridnoise.theory.state_space_modes`), s;
- the cumulants for 1 and for 16 random sources with those modes, s; the second over 16
  is the cost per source, which ``benchmarks/paper_runtimes.py``'s Fig. 6 estimate scales
  to pegase9241 (381 sources) where one decomposition alone takes most of an hour.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from gridnoise.grids import load_grid
from gridnoise.inertia import inertia_profile
from gridnoise.jobs.noise import THEORY_TOL as TOL  # the jobs' accuracy
from gridnoise.noise import LevyNoise
from gridnoise.operating_point import solve_operating_point
from gridnoise.theory import state_space_modes, stationary_cumulants

_spec = importlib.util.spec_from_file_location("_machine", Path(__file__).with_name("_machine.py"))
_machine = importlib.util.module_from_spec(_spec)  # by path, as the other benchmarks
_spec.loader.exec_module(_machine)
cpu = _machine.cpu

NOISE = LevyNoise(sigma=0.1, skewness=1.5, kurtosis=4.0, tau0=300.0)  # Figs. 5 and 6


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("grids", nargs="+")
    args = ap.parse_args(argv)
    print(f"machine: {cpu()}")
    with threadpool_limits(1):
        for case in args.grids:
            grid = load_grid(case)
            op = solve_operating_point(grid)
            m, d = inertia_profile(grid, "realistic")
            t = time.perf_counter()
            system = state_space_modes(op.laplacian, m, d)
            t_eig = time.perf_counter() - t
            sources = np.random.default_rng(0).choice(grid.n_buses, 16, replace=False)
            times = []
            for src in (sources[:1], sources):
                t = time.perf_counter()
                stationary_cumulants(
                    op.laplacian, m, d, src, NOISE.tau0, NOISE.rates, system=system, tol=TOL
                )
                times.append(time.perf_counter() - t)
            states = grid.n_buses + int(np.sum(m > 0))
            print(
                f"{case}: {grid.n_buses} nodes, {states} states: eigendecomposition "
                f"{t_eig:.1f} s; 1 source {times[0]:.2f} s; 16 sources {times[1]:.2f} s "
                f"({times[1] / 16:.3f} s per source)"
            )


if __name__ == "__main__":
    main()
