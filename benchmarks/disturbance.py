"""The Fig. 1 disturbance job's integration: the old per-step loop against the observed run.

Run ``python benchmarks/disturbance.py`` (``--quick``: 0.5 s instead of 2.5 s simulated).
The problem is ``configs/fig1-small.yaml``'s: pegase2869, 900 MW lost at bus 1889 from
t = 0, dt = 0.002 s, the profiles ``homogeneous`` (m = 1, d = 0.5: RK4) and ``realistic``
(ROS34PW2). Per profile, in this one run on this machine:

- ``per-step loop``: the integration as gridnoise did it before the observer API, one
  :func:`~gridnoise.dynamics.propagate` call per step (each builds the kernel again: the
  locality order, and for ROS34PW2 the sparse LU) and the RoCoF evaluated with numpy;
- ``observed``: :func:`gridnoise.dynamics.step_response`'s integration, one kernel and
  one compiled run through all steps (:func:`gridnoise.dynamics.integrate`);

as the median wall-clock seconds of ``--repeats`` calls (after one call that compiles),
BLAS pinned to one thread, the largest difference of the |RoCoF| (relative to the largest
|RoCoF|) and the fraction of |RoCoF| values that are bitwise equal. The states are bitwise
equal; the inertial nodes' θ̈ comes from the kernel's own force evaluation instead of
numpy's (another sine, another summation order), and the float32 |RoCoF| then differs by
one float32 rounding (6e-8 of the value) where the two float64 values straddle it. The
machine may be shared: the load average is printed beside.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from gridnoise.dynamics import SwingSystem, choose_scheme, propagate, step_count
from gridnoise.dynamics._disturbance import _integrate
from gridnoise.grids import load_grid
from gridnoise.inertia import inertia_profile
from gridnoise.operating_point import solve_operating_point

_spec = importlib.util.spec_from_file_location("_machine", Path(__file__).with_name("_machine.py"))
_machine = importlib.util.module_from_spec(_spec)  # by path: tests load this file by path too,
_spec.loader.exec_module(_machine)  # and benchmarks/ on sys.path would shadow the sweep package
cpu = _machine.cpu

CASE, BUS, DELTA_P_MW, DT = "pegase2869", 1889, 900.0, 0.002
PROFILES = [("homogeneous", {"m": 1.0, "d": 0.5}), ("realistic", {})]


def per_step_loop(system, bus, delta_p, n_at, n_end, dt, scheme):
    """The integration of the step response before the observer API: one propagate per step.

    Returns |RoCoF| (steps n_at..n_end-1, N) as float32, max |θ̇| (N,) and the RoCoF at
    t = at⁺ (N,), as :func:`gridnoise.dynamics._disturbance._integrate` does.
    """
    n = system.n_nodes
    inertial = system.second_order
    minv = np.where(inertial, 1.0 / np.where(inertial, system.inertia, 1.0), 0.0)
    i, j = system.edges.T
    rocof = np.zeros((n_end - n_at, n), dtype=np.float32)
    speed = np.zeros(n)
    initial = np.full(n, np.nan)
    delta, omega, prev = np.zeros(n), np.zeros(n), np.zeros(n)
    forcing = np.zeros((1, 1, 1))
    fo = ~inertial
    for k in range(n_end):
        lost = delta_p if k >= n_at else 0.0
        if k >= n_at:
            th = system.theta0 + delta
            flow = system.susceptance * np.sin(th[i] - th[j])
            net = system.power - np.bincount(i, flow, n) + np.bincount(j, flow, n)
            net[bus] -= lost
            a = (net - system.damping * omega) * minv
            if k == n_at:
                initial[inertial] = a[inertial]
            rocof[k - n_at, inertial] = np.abs(a[inertial])
            speed[inertial] = np.maximum(speed[inertial], np.abs(omega[inertial]))
        forcing[0, 0, 0] = -lost
        d1, w1 = propagate(
            system,
            delta[:, None],
            omega[:, None],
            dt=dt,
            n_steps=1,
            sources=[bus],
            forcing=forcing,
            dynamics="nonlinear",
            scheme=scheme,
        )
        nxt, omega = d1[:, 0].copy(), w1[:, 0].copy()
        if k > n_at:  # central differences at first-order nodes, both sides after the step
            rocof[k - n_at, fo] = np.abs(nxt[fo] - 2.0 * delta[fo] + prev[fo]) / dt**2
            speed[fo] = np.maximum(speed[fo], np.abs(nxt[fo] - prev[fo]) / (2.0 * dt))
        prev, delta = delta, nxt
    if len(rocof) > 1:
        rocof[0, fo] = rocof[1, fo]
    return rocof, speed, initial


def median_wall(fn, repeats: int) -> tuple[float, object]:
    """Median wall seconds of ``fn()`` over ``repeats`` calls, and the last result."""
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="0.5 s simulated instead of 2.5 s")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    duration = 0.5 if args.quick else 2.5
    grid = load_grid(CASE)
    op = solve_operating_point(grid)
    bus = int(grid.index_of([BUS])[0])
    dp = DELTA_P_MW / grid.base_mva
    n_end = step_count(duration, DT, "duration")
    print(f"CPU: {cpu()}; load average {os.getloadavg()[0]:.1f}")
    print(
        f"{CASE} (N = {grid.n_buses}), {DELTA_P_MW:g} MW lost at bus {BUS}, dt = {DT} s, "
        f"{n_end} steps, median of {args.repeats}"
    )
    print(
        f"{'profile':<12} {'scheme':<9} {'per-step loop':>14} {'observed':>9} {'speedup':>8} "
        f"{'max |Δ RoCoF|/max':>18} {'bitwise equal':>13}"
    )
    with threadpool_limits(limits=1):
        for profile, kw in PROFILES:
            m, d = inertia_profile(grid, profile, **kw)
            system = SwingSystem.from_grid(grid, op.theta, m, d)
            scheme = choose_scheme(system, DT, "auto")[0].value
            _integrate(system, bus, dp, 0, 2, DT, scheme)  # compile (or load) the kernels
            per_step_loop(system, bus, dp, 0, 2, DT, scheme)
            old_s, old = median_wall(
                lambda s=system, k=scheme: per_step_loop(s, bus, dp, 0, n_end, DT, k), args.repeats
            )
            new_s, new = median_wall(
                lambda s=system, k=scheme: _integrate(s, bus, dp, 0, n_end, DT, k), args.repeats
            )
            diff = np.abs(new[0] - old[0]).max() / np.abs(old[0]).max()
            same = np.mean(new[0] == old[0])
            print(
                f"{profile:<12} {scheme:<9} {old_s:>12.2f} s {new_s:>7.2f} s "
                f"{old_s / new_s:>7.1f}x {diff:>18.1e} {same:>13.1%}"
            )


if __name__ == "__main__":
    main()
