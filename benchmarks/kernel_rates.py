"""RK4 and ROS34PW2 node-steps per CPU second of the gridnoise that Python imports.

Run ``python benchmarks/kernel_rates.py``; to compare commits on one machine, run it with
each checkout first on the path, one after another:

    git worktree add /tmp/before <commit>
    PYTHONPATH=/tmp/before python benchmarks/kernel_rates.py
    python benchmarks/kernel_rates.py

It uses nothing but ``simulate`` (so it runs on older commits too): pegase2869, R = 64,
dt = 0.01 s, RK4 on ``homogeneous`` m = 1, d = 0.5 and ROS34PW2 on ``realistic``; CPU
seconds of a long run (300 steps each; ROS34PW2's was 60 before 2026-12-24, too short
for this machine's noise) minus a short one (set-up), medians of ``--repeats`` (default
3), BLAS on one thread.

``--parts`` (this commit's private kernels, not older ones) adds what one ROS34PW2 step
is made of on the same system, in the kernel's row order (the factor's pivot order): its
four line-force passes (and the same in RK4's locality order), its four sparse
triangular solves in place, its stage arithmetic and the sample after it, each timed
alone (medians of 7 x 100 calls), and the rate the line forces and solves alone would
allow; then what the machine allows them: the line forces' sines at the polynomial's
throughput, the stage arithmetic's reads and writes (counted from their loops) at
the rate of a triad on arrays of the same size, and the solves' traffic: x to and from
the L3 (each element read and written once per substitution) at that rate, and each
nonzero's row update (R elements read and written) at the rate of a triad in half of a
core's L2 (its size read from sysfs).

``--histogram`` adds the RK4 rate with a 60-bin histogram of the angle at five
observation nodes, as the figure configs keep, against the rate without, on pegase2869
(R = 64) and on pegase9241 (R = 32, ``configs/fig4.yaml``'s job): the cost of the
sample buffer that histograms and series read.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from _machine import cpu, l2_bytes  # noqa: E402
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


def rate(
    system: SwingSystem, scheme: str, steps: int, repeats: int, r: int = R, **options
) -> float:
    """Node-steps per CPU second of ``simulate`` (N × (steps − 12) × r / CPU seconds)."""
    src = int(np.argmax(system.power))

    def cpu(k: int) -> float:
        c = time.process_time()
        simulate(
            system,
            NOISE,
            [src],
            dt=DT,
            duration=k * DT,
            realisations=r,
            seed=1,
            scheme=scheme,
            **options,
        )
        return time.process_time() - c

    cpu(12)  # compile or load the kernels
    with threadpool_limits(limits=1):
        full = statistics.median(cpu(steps) for _ in range(repeats))
        setup = statistics.median(cpu(12) for _ in range(repeats))
    return system.n_nodes * r * (steps - 12) / (full - setup)


def histogram_cost(repeats: int) -> None:
    """RK4 rates with and without a histogram at five observation nodes."""
    for case, r, steps in (("pegase2869", R, 300), ("pegase9241", 32, 150)):
        grid = load_grid(case)
        system = SwingSystem.from_grid(
            grid,
            solve_operating_point(grid).theta,
            *inertia_profile(grid, "homogeneous", m=1.0, d=0.5),
        )
        src = int(np.argmax(system.power))
        observe = [src, *(k for k in (0, 1, 2, 3, 4) if k != src)][:5]
        hist = dict(observe=observe, histogram_bins=60)
        plain, with_hist = [], []
        for _ in range(repeats):  # alternating
            plain.append(rate(system, "rk4", steps, 1, r))
            with_hist.append(rate(system, "rk4", steps, 1, r, **hist))
        a, b = statistics.median(plain), statistics.median(with_hist)
        print(
            f"{case} (N = {system.n_nodes}), R = {r}, RK4: {a / 1e6:.1f} M node-steps/s, "
            f"{b / 1e6:.1f} M with a 60-bin histogram at 5 nodes ({100 * (a / b - 1):+.1f} % "
            f"time; medians of {repeats} alternating runs)"
        )


def ros_parts(system: SwingSystem) -> None:
    """Time the parts of one ROS34PW2 step (µs) on ``system`` at R realisations."""
    from gridnoise.dynamics._kernels import accumulate_sample, line_forces, network_mean
    from gridnoise.dynamics._memory import zeros
    from gridnoise.dynamics._stiff import (
        _finish,
        _first_rhs,
        _solve,
        _stage_omega,
        _stage_prepare,
        factor_order,
        factorise,
        ros34pw2_transformed,
    )
    from gridnoise.dynamics._system import locality_order, permuted

    # the kernel's rows: the pivot order of the factor of the system in locality order
    local = permuted(system, locality_order(system))
    sysm = permuted(local, factor_order(local, DT))
    n = sysm.n_nodes
    factor = factorise(sysm, DT, natural=True)
    fac = factor.solve_arrays()
    a, c, _, gamma = ros34pw2_transformed()
    hg = DT * gamma
    rng = np.random.default_rng(0)
    # laid out as the kernel's arrays: one block, each array on a cache line
    d, w, zd, zw, force, x, y, mbar, ud, uw, moments = zeros(
        [(n, R)] * 7 + [(R,)] + [(4, n, R)] * 2 + [(5, n, R)]
    )
    for arr in (d, w, zd, zw, force):
        arr[...] = rng.normal(0.0, 0.01, (n, R))
    for arr in (ud, uw):
        arr[...] = rng.normal(0.0, 1e-3, (4, n, R))
    order2 = np.ascontiguousarray(sysm.second_order, dtype=np.bool_)
    p, dmp, mi = (np.array(x, dtype=np.float64) for x in (sysm.power, sysm.damping, sysm.inertia))
    u0, u1 = np.uint64(0), np.uint64(R)

    def edges(s: SwingSystem):
        return (
            np.ascontiguousarray(s.edges[:, 0]),
            np.ascontiguousarray(s.edges[:, 1]),
            np.ascontiguousarray(s.susceptance, dtype=np.float64),
            np.ascontiguousarray(s.edge_delta0, dtype=np.float64),
        )

    def micro(fn) -> float:
        fn()
        times = []
        for _ in range(7):
            t0 = time.perf_counter()
            for _ in range(100):
                fn()
            times.append((time.perf_counter() - t0) / 100)
        return statistics.median(times) * 1e6

    kernel_edges, local_edges = edges(sysm), edges(local)
    minus = (*kernel_edges[:2], -kernel_edges[2], kernel_edges[3])
    # the first stage's line sums (into force, zeroed first), the later stages' flows
    # straight into their right-hand sides (weights negated, no zeroing)
    first = micro(lambda: line_forces(d, u0, u1, *kernel_edges, False, force, True, True))
    later = micro(lambda: line_forces(zd, u0, u1, *minus, False, x, False, False))
    lines = first + 3 * later
    # the same lines in RCM's locality order, which RK4 keeps (on the same random state:
    # only the access pattern differs, which is what the timing compares)
    local_lines = micro(lambda: line_forces(zd, u0, u1, *local_edges, False, force, False, True))
    # a solve in place on a fresh copy each time (solving a solve's output again and
    # again would drift into denormals), less the copy; x is laid out as the kernel's

    def fresh_solve() -> None:
        np.copyto(x, ud[1])
        _solve(x, u0, u1, *fac)

    solve = 4 * (micro(fresh_solve) - micro(lambda: np.copyto(x, ud[1])))
    args = (c, p, mi, dmp, order2, u0, u1)
    stages = (
        micro(lambda: _first_rhs(hg, w, uw[0], x, force, p, mi, dmp, order2, u0, u1))
        + sum(
            micro(lambda s=s: _stage_prepare(s, DT, hg, d, w, zd, zw, ud, uw, x, y, a, *args))
            for s in range(1, 4)
        )
        + sum(micro(lambda s=s: _stage_omega(s, hg, ud, uw, order2, u0, u1)) for s in range(3))
        + micro(lambda: _finish(hg, d, w, zd, zw, ud[3], uw[3], order2, u0, u1))
    )
    # a sample after each step: the network mean, then the moment sums
    sample = micro(lambda: network_mean(d, u0, u1, mbar)) + micro(
        lambda: accumulate_sample(d, u0, u1, mbar, moments, False)
    )
    step = lines + solve + stages + sample
    print(
        f"ROS34PW2 step parts (pegase2869 realistic, R = {R}; nnz(L + U) = {factor.nnz}, "
        f"{len(sysm.edges)} lines; rows in the factor's pivot order): 4 line-force passes "
        f"{lines:.0f} us ({4 * local_lines:.0f} us in RCM order, into zeroed sums), "
        f"4 in-place solves {solve:.0f} us, stage arithmetic "
        f"{stages:.0f} us, the sample {sample:.0f} us; {step:.0f} us a step "
        f"({n * R / step:.1f} M node-steps/s); the line forces and solves alone allow "
        f"{n * R / (lines + solve):.1f} M"
    )
    # what the machine allows those parts: the line forces' sines at the polynomial's
    # throughput, and the stage arithmetic's traffic at the triad rate on arrays of
    # that size (too large for a core's L2, held by the L3)
    from integrator import _sine_loop, triad_bandwidth

    xs = rng.uniform(-1.0, 1.0, 8192)
    ys = np.empty_like(xs)
    sine_rate = 20 * xs.size / (micro(lambda: _sine_loop(xs, ys, 20)) * 1e-6)
    sines = 4 * len(sysm.edges) * R
    bandwidth = triad_bandwidth(n * R, 7)
    # the stage arithmetic's reads and writes, counted from its loops (each element of
    # each array once): per step, 20 elements on a first-order row and 49 on a
    # second-order one (ω too, and _stage_omega)
    n2 = int(order2.sum())
    stage_bytes = 8.0 * R * (20 * (n - n2) + 49 * n2)
    print(
        f"  the machine: the line forces' {sines / 1e6:.2f} M sines take "
        f"{1e6 * sines / sine_rate:.0f} us at {sine_rate / 1e9:.2f} G/s (of their "
        f"{lines:.0f} us); the stage arithmetic moves {stage_bytes / 1e6:.1f} MB, "
        f"{1e6 * stage_bytes / bandwidth:.0f} us at the {bandwidth / 1e9:.0f} GB/s of a "
        f"triad on {8 * n * R / 1e6:.2f} MB arrays (of its {stages:.0f} us)"
    )
    # the solves: each substitution reads and writes every element of x at least once
    # (from and to the L3: x is larger than a core's L2) and reads its factor's values
    # and indices (16 B per nonzero; the pointers are left out), and every strict nonzero of
    # L and U reads and writes a row of x (R elements), within the core's caches (the
    # rows of a column are scattered in the pivot order), at the rate of a triad in L2
    l2 = l2_bytes()
    l2_triad = triad_bandwidth(l2 // 48, 7)  # three arrays in half the L2
    nnz_strict = len(fac[2]) + len(fac[5])
    solve_l3 = 4 * (4.0 * 8 * n * R + 16.0 * nnz_strict)
    solve_rows = 4 * 16.0 * R * nnz_strict
    sample_bytes = 11.0 * 8 * n * R  # the mean reads d; the sums read d, c, RMW 4 planes
    print(
        f"  the solves move {solve_l3 / 1e6:.1f} MB to and from the L3, "
        f"{1e6 * solve_l3 / bandwidth:.0f} us at that triad's rate, and their "
        f"{nnz_strict} nonzeros' row updates {solve_rows / 1e6:.1f} MB within the core's "
        f"caches, {1e6 * solve_rows / l2_triad:.0f} us at the {l2_triad / 1e9:.0f} GB/s "
        f"of a triad in L2 ({l2 // 1024} KB), together "
        f"{1e6 * (solve_l3 / bandwidth + solve_rows / l2_triad):.0f} us (of their "
        f"{solve:.0f} us); the sample moves {sample_bytes / 1e6:.1f} MB in its "
        f"{sample:.0f} us, {sample_bytes / sample / 1e3:.0f} GB/s (read-modify-writes, "
        "which need no line read for ownership as a triad's fresh writes do)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--parts", action="store_true", help="also time the parts of a ROS34PW2 step")
    ap.add_argument(
        "--histogram", action="store_true", help="also time RK4 with a histogram at 5 nodes"
    )
    args = ap.parse_args()
    grid = load_grid("pegase2869")
    theta = solve_operating_point(grid).theta
    homogeneous = SwingSystem.from_grid(
        grid, theta, *inertia_profile(grid, "homogeneous", m=1.0, d=0.5)
    )
    realistic = SwingSystem.from_grid(grid, theta, *inertia_profile(grid, "realistic"))
    ros = rate(realistic, "ros34pw2", 300, args.repeats)
    rk4 = rate(homogeneous, "rk4", 300, args.repeats)
    print(f"CPU: {cpu()}")
    print(f"gridnoise from {gridnoise.__file__}")
    print(
        f"pegase2869, R = {R}, dt = {DT} s: ROS34PW2 (realistic) {ros / 1e6:.2f} M, "
        f"RK4 (homogeneous) {rk4 / 1e6:.1f} M node-steps/s per core; ratio {ros / rk4:.3f}"
    )
    if args.parts:
        with threadpool_limits(limits=1):
            ros_parts(realistic)
    if args.histogram:
        histogram_cost(args.repeats)


if __name__ == "__main__":
    main()
