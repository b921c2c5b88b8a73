"""RK4 and ROS34PW2 node-steps per CPU second of the gridnoise that Python imports.

Run ``python benchmarks/kernel_rates.py``; to compare commits on one machine, run it with
each checkout first on the path, one after another:

    git worktree add /tmp/before <commit>
    PYTHONPATH=/tmp/before python benchmarks/kernel_rates.py
    python benchmarks/kernel_rates.py

It uses nothing but ``simulate`` (so it runs on older commits too): pegase2869, R = 64,
dt = 0.01 s, RK4 on ``homogeneous`` m = 1, d = 0.5 and ROS34PW2 on ``realistic``; CPU
seconds of a long run minus a short one (set-up), medians of ``--repeats`` (default 3),
BLAS on one thread.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from _machine import cpu  # noqa: E402
from threadpoolctl import threadpool_limits

import gridnoise
from gridnoise.dynamics import SwingSystem, simulate
from gridnoise.grids import load_grid
from gridnoise.inertia import inertia_profile
from gridnoise.noise import LevyNoise
from gridnoise.operating_point import solve_operating_point

R = 64
DT = 0.01
NOISE = LevyNoise(sigma=0.01, skewness=-0.15, kurtosis=0.4, tau0=1.0)


def rate(system: SwingSystem, scheme: str, steps: int, repeats: int) -> float:
    """Node-steps per CPU second of ``simulate`` (N × (steps − 12) × R / CPU seconds)."""
    src = int(np.argmax(system.power))

    def cpu(k: int) -> float:
        c = time.process_time()
        simulate(
            system, NOISE, [src], dt=DT, duration=k * DT, realisations=R, seed=1, scheme=scheme
        )
        return time.process_time() - c

    cpu(12)  # compile or load the kernels
    with threadpool_limits(limits=1):
        full = statistics.median(cpu(steps) for _ in range(repeats))
        setup = statistics.median(cpu(12) for _ in range(repeats))
    return system.n_nodes * R * (steps - 12) / (full - setup)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    grid = load_grid("pegase2869")
    theta = solve_operating_point(grid).theta
    homogeneous = SwingSystem.from_grid(
        grid, theta, *inertia_profile(grid, "homogeneous", m=1.0, d=0.5)
    )
    realistic = SwingSystem.from_grid(grid, theta, *inertia_profile(grid, "realistic"))
    ros = rate(realistic, "ros34pw2", 60, args.repeats)
    rk4 = rate(homogeneous, "rk4", 300, args.repeats)
    print(f"CPU: {cpu()}")
    print(f"gridnoise from {gridnoise.__file__}")
    print(
        f"pegase2869, R = {R}, dt = {DT} s: ROS34PW2 (realistic) {ros / 1e6:.2f} M, "
        f"RK4 (homogeneous) {rk4 / 1e6:.1f} M node-steps/s per core; ratio {ros / rk4:.3f}"
    )


if __name__ == "__main__":
    main()
