"""Single-core figures of the ensemble integrator against numpy and solve_ivp baselines.

Run ``python benchmarks/integrator.py`` (``--quick`` for a shorter run). Everything is
measured in this one run on this machine, single-threaded (BLAS pinned to 1 thread):

(a) non-stiff: case118 and pegase2869, ``homogeneous`` m = 1, d = 0.5, dt = 0.01 s,
    R = 64: node-steps per second (N × steps × R / time) of :func:`simulate` with its
    streaming statistics, the statistics' overhead, the extra cost per step of the
    frequency and line-flow statistics (``observables``), and two baselines written here — a
    per-realisation numpy + scipy.sparse RK4 (with running sums of the deviations) and
    a per-realisation ``solve_ivp`` (RK45).
(b) stiff: pegase2869 ``realistic``: simulated seconds × realisations per second
    of ROS34PW2 at the step that keeps κ2 within 1% (checked here with common random
    numbers against a 4× finer step), of explicit RK4 at its stability limit and of
    ``solve_ivp`` (BDF with the sparse analytic Jacobian).
(c) the machine's bounds: sine throughput and a STREAM-like triad, and the fraction of
    the resulting bound that the RK4 kernel reaches.
(d) ``--only threads`` (wall clock): ``simulate(threads=2)`` against one thread on
    pegase2869, R = 64; a thread's share alone; the same split in two processes at
    once (what the split gets without sharing a process) and two processes of all R
    realisations each at once (the two cores without the split); 4 jobs on 2 processes
    against 1 process with 2 threads; the machine's two-core scaling.

Baselines are timed on short runs and extrapolated (they scale linearly in time and
R); each figure is the median of ``--repeats`` repeats. Times are CPU seconds of this
single-threaded process, which on a shared machine discount the time it was
descheduled (the integrator's wall-clock rate is printed beside).
"""

from __future__ import annotations

import argparse
import functools
import math
import multiprocessing
import os
import statistics
import time

import numba as nb
import numpy as np
import scipy.sparse as sp
from _machine import cpu  # noqa: E402
from scipy.integrate import solve_ivp
from threadpoolctl import threadpool_limits

from gridnoise.dynamics import SwingSystem, propagate, rk4_stability_limit, simulate
from gridnoise.dynamics._kernels import fast_sin
from gridnoise.dynamics._timestep import jacobian, rk4_step_limit
from gridnoise.grids import load_grid
from gridnoise.inertia import inertia_profile
from gridnoise.noise import LevyNoise
from gridnoise.operating_point import solve_operating_point

R = 64
DT = 0.01
#: Issue #11's targets per case: M node-steps/s per core (RK4 + statistics, one thread)
#: and the ratio to the numpy baseline (None: no ratio target; the older 15x / 5x shown).
TARGETS = {"case118": (80.0, None), "pegase2869": (100.0, 12.0), "gb": (80.0, None)}


def median_time(fn, repeats: int) -> tuple[float, float]:
    """Median wall and CPU seconds of ``fn()`` over ``repeats`` calls."""
    walls, cpus = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


#: Grids loaded as the paper configs load them: GB with the buses joined by |x| < 1e-4 pu
#: merged (``configs/fig3.yaml``; 2,155 buses, RK4-stable at dt = 0.01 s, unmerged 0.0045 s).
MERGE_BELOW = {"gb": 1e-4}


def build(name: str, profile: str) -> SwingSystem:
    grid = load_grid(name, merge_below=MERGE_BELOW.get(name))
    op = solve_operating_point(grid)
    if profile == "homogeneous":
        m, d = inertia_profile(grid, "homogeneous", m=1.0, d=0.5)
    else:
        m, d = inertia_profile(grid, profile)
    return SwingSystem.from_grid(grid, op.theta, m, d)


def source_of(system: SwingSystem) -> int:
    return int(np.argmax(system.power))


# ---------------------------------------------------------------- baselines


def numpy_rk4(system: SwingSystem, noise: np.ndarray, src: int, dt: float) -> np.ndarray:
    """One realisation, the plainest RK4: scipy.sparse incidence products, running sums of x.

    ω' = (P − A (b sin(Δ⁰ + Aᵀ δ)) − d ω + δP) / m with A the node-line incidence matrix;
    δ' = ω. Every node second order (the ``homogeneous`` profile).
    """
    n = system.n_nodes
    i, j = system.edges.T
    e = len(i)
    cols = np.r_[np.arange(e), np.arange(e)]
    inc = sp.csr_matrix((np.r_[np.ones(e), -np.ones(e)], (np.r_[i, j], cols)), shape=(n, e))
    inc_t = inc.T.tocsr()
    b, d0 = system.susceptance, system.edge_delta0
    p, minv, damp = system.power, 1.0 / system.inertia, system.damping
    delta, omega = np.zeros(n), np.zeros(n)
    s1, s2 = np.zeros(n), np.zeros(n)
    h2, h6 = 0.5 * dt, dt / 6.0

    def accel(dl, om, dp):
        a = p - inc @ (b * np.sin(d0 + inc_t @ dl)) - damp * om
        a[src] += dp
        return a * minv

    for dp in noise:
        a1 = accel(delta, omega, dp)
        w2 = omega + h2 * a1
        a2 = accel(delta + h2 * omega, w2, dp)
        w3 = omega + h2 * a2
        a3 = accel(delta + h2 * w2, w3, dp)
        w4 = omega + dt * a3
        a4 = accel(delta + dt * w3, w4, dp)
        delta = delta + h6 * (omega + 2.0 * w2 + 2.0 * w3 + w4)
        omega = omega + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        x = delta - delta.mean()
        s1 += x
        s2 += x * x
    return s2


def swing_rhs_factory(system: SwingSystem, times: np.ndarray, noise: np.ndarray, src: int):
    """f(t, y) of `eq:generators` for solve_ivp, y = (δ, ω_g); δP linearly interpolated."""
    n = system.n_nodes
    gen = np.flatnonzero(system.second_order)
    load = np.flatnonzero(~system.second_order)
    i, j = system.edges.T
    b, d0 = system.susceptance, system.edge_delta0

    def rhs(t, y):
        delta = y[:n]
        flow = b * np.sin(d0 + delta[i] - delta[j])
        net = system.power - (np.bincount(i, flow, n) - np.bincount(j, flow, n))
        net[src] += np.interp(t, times, noise)
        out = np.empty_like(y)
        out[gen] = y[n:]
        out[load] = net[load] / system.damping[load]
        out[n:] = (net[gen] - system.damping[gen] * y[n:]) / system.inertia[gen]
        return out

    def jac(_t, y):
        theta = system.theta0 + y[:n]
        w = b * np.cos(theta[i] - theta[j])
        lap = sp.coo_matrix((np.r_[-w, -w], (np.r_[i, j], np.r_[j, i])), shape=(n, n))
        lap = (lap + sp.diags(np.bincount(i, w, n) + np.bincount(j, w, n))).tocsr()
        return _jacobian_from(system, lap)

    return rhs, jac


def _jacobian_from(system: SwingSystem, lap: sp.csr_matrix) -> sp.csr_matrix:
    n = system.n_nodes
    gen = np.flatnonzero(system.second_order)
    sel = sp.csr_matrix((np.ones(len(gen)), (gen, np.arange(len(gen)))), shape=(n, len(gen)))
    m, d = system.inertia[gen], system.damping
    top = sp.hstack([-sp.diags(np.where(system.second_order, 0.0, 1.0 / d)) @ lap, sel])
    bottom = sp.hstack([-sp.diags(1.0 / m) @ lap[gen], -sp.diags(d[gen] / m)])
    return sp.vstack([top, bottom]).tocsc()


def ivp_rate(system, method, t_span, rtol, atol, use_jac, seed=0) -> float:
    """Simulated seconds per CPU second of one solve_ivp realisation."""
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, t_span + 2 * DT, DT)
    noise = 0.01 * rng.standard_normal(len(times))
    rhs, jac = swing_rhs_factory(system, times, noise, source_of(system))
    y0 = np.zeros(system.n_nodes + int(system.second_order.sum()))
    kw = {"jac": jac} if use_jac else {}
    c0 = time.process_time()
    sol = solve_ivp(rhs, (0.0, t_span), y0, method=method, rtol=rtol, atol=atol, **kw)
    cpu = time.process_time() - c0
    if not sol.success:
        raise RuntimeError(f"solve_ivp {method} failed: {sol.message}")
    return t_span / cpu


# ---------------------------------------------------------------- machine bounds


@nb.njit(cache=True)
def _sine_loop(x, out, reps):
    for _ in range(reps):
        for k in range(x.shape[0]):
            out[k] = fast_sin(x[k])


@nb.njit(cache=True)
def _libm_loop(x, out, reps):
    for _ in range(reps):
        for k in range(x.shape[0]):
            out[k] = math.sin(x[k])


@nb.njit(cache=True)
def _triad(a, b, c, s, reps):
    for _ in range(reps):
        for k in range(a.shape[0]):
            a[k] = b[k] + s * c[k]


def machine_bounds(repeats: int) -> dict[str, float]:
    x = np.random.default_rng(0).uniform(-1.0, 1.0, 8192)
    out = np.empty_like(x)
    _sine_loop(x, out, 1)
    _libm_loop(x, out, 1)
    reps = 2000
    fast = median_time(lambda: _sine_loop(x, out, reps), repeats)[1]
    libm = median_time(lambda: _libm_loop(x, out, 200), repeats)[1]
    res = {"sine_fast": reps * x.size / fast, "sine_libm": 200 * x.size / libm}
    res["bw_dram"] = triad_bandwidth(2**23, repeats)  # three 64 MB arrays
    return res


def triad_bandwidth(size: int, repeats: int) -> float:
    """Bytes/s of a[k] = b[k] + s c[k] on arrays of ``size`` doubles (24 B per element)."""
    a, b, c = np.zeros(size), np.ones(size), np.ones(size)
    _triad(a, b, c, 0.5, 1)
    reps = max(1, 2**27 // size)
    cpu = median_time(lambda: _triad(a, b, c, 0.5, reps), repeats)[1]
    return 24.0 * size * reps / cpu


def rk4_bytes_per_node_step(system: SwingSystem) -> float:
    """Bytes moved per node-step by the fused RK4 kernel (counted from its loops).

    Per stage, per line: 2 state reads and 2 force read-writes (6 elements, E/N lines
    per node); the node updates of the four stages (second-order nodes, forces read and
    re-zeroed) move 8 + 11 + 11 + 9 elements; 8 bytes per element.
    """
    lines = system.n_edges / system.n_nodes
    return 8.0 * (4 * 6 * lines + 39)


# ---------------------------------------------------------------- sections


def nonstiff(name: str, repeats: int, quick: bool, bounds: dict) -> float:
    system = build(name, "homogeneous")
    n, src = system.n_nodes, source_of(system)
    noise = LevyNoise(sigma=0.01, skewness=-0.15, kurtosis=0.4, tau0=1.0)
    steps = int(np.clip(2e8 / (n * R), 100, 5000)) // (4 if quick else 1)
    duration = steps * DT

    def ours(sampled: bool, observables=()):
        burn = 0.0 if sampled else duration - 2 * DT
        return simulate(
            system,
            noise,
            [src],
            dt=DT,
            duration=duration,
            burn_in=burn,
            realisations=R,
            seed=1,
            scheme="rk4",
            observables=observables,
        )

    def ours_short(sampled: bool, observables=()):
        burn = 0.0 if sampled else 10 * DT - 2 * DT
        return simulate(
            system,
            noise,
            [src],
            dt=DT,
            duration=10 * DT,
            burn_in=burn,
            realisations=R,
            seed=1,
            scheme="rk4",
            observables=observables,
        )

    ours(True)  # compile / warm caches
    rate = {}
    for sampled in (True, False):
        wall, cpu = median_time(lambda s=sampled: ours(s), repeats)
        setup, setup_cpu = median_time(lambda s=sampled: ours_short(s), repeats)
        rate[sampled] = n * R * (steps - 10) / (cpu - setup_cpu)
        rate[(sampled, "wall")] = n * R * (steps - 10) / (wall - setup)
    overhead = rate[False] / rate[True] - 1.0
    both = ("frequency", "flow")
    ours(True, both)
    wall, cpu = median_time(lambda: ours(True, both), repeats)
    setup, setup_cpu = median_time(lambda: ours_short(True, both), repeats)
    rate["observables"] = n * R * (steps - 10) / (cpu - setup_cpu)
    extra = rate[True] / rate["observables"] - 1.0
    # numpy baseline: one realisation, extrapolated (it is a loop over realisations)
    base_steps = max(250, steps // 4)  # long enough (>= ~0.1 s) for a stable timing
    dp = 0.01 * np.random.default_rng(0).standard_normal(base_steps)
    numpy_rk4(system, dp[:2], src, DT)
    with threadpool_limits(limits=1):
        _, cpu = median_time(lambda: numpy_rk4(system, dp, src, DT), repeats)
    numpy_rate = n * base_steps / cpu
    ivp_span = 20 * DT if n > 1000 else 200 * DT
    with threadpool_limits(limits=1):
        ivp = statistics.median(
            ivp_rate(system, "RK45", ivp_span, 1e-6, 1e-9, False, seed=k) for k in range(repeats)
        )
    ivp_rate_ns = n * ivp / DT
    sines = 4.0 * system.n_edges / n
    t_sine = sines / bounds["sine_fast"]
    working_set = 7 * n * R  # doubles: δ, ω, stage δ and ω, two increments, forces
    bandwidth = triad_bandwidth(working_set // 3, repeats)
    t_mem = rk4_bytes_per_node_step(system) / bandwidth
    bound = 1.0 / max(t_sine, t_mem)
    rate_target, target = TARGETS.get(name, (None, None))
    target = target or (15.0 if n < 1000 else 5.0)
    print(f"\n[{name}, homogeneous m=1 d=0.5, dt={DT}, R={R}, N={n}, E={system.n_edges}]")
    print(
        f"  gridnoise RK4 + streaming statistics : {rate[True] / 1e6:7.1f} M node-steps/s"
        f" per core (wall clock: {rate[(True, 'wall')] / 1e6:.1f}; target >= {rate_target:g} M)"
    )
    print(
        f"  gridnoise RK4 without statistics     : {rate[False] / 1e6:7.1f} M node-steps/s"
        f"  -> statistics overhead {100 * overhead:.1f}%"
    )
    print(
        f"  + frequency and flow statistics      : {rate['observables'] / 1e6:7.1f} M node-steps/s"
        f"  -> extra cost per step {100 * extra:.1f}% over angles alone (target <= 40%;"
        f" observables: [angle] runs no observable code)"
    )
    print(
        f"  numpy + scipy.sparse RK4, per real.  : {numpy_rate / 1e6:7.2f} M node-steps/s per core"
        f"  (extrapolated from {base_steps} steps x 1 realisation)"
    )
    print(
        f"  solve_ivp RK45 (rtol 1e-6), per real.: {ivp_rate_ns / 1e6:7.3f} M node-steps/s"
        f" equivalent at dt={DT} (extrapolated from {ivp_span:g} s x 1 realisation)"
    )
    print(
        f"  ratio vs numpy: {rate[True] / numpy_rate:6.1f}x (target >= {target:g}x); "
        f"vs solve_ivp: {rate[True] / ivp_rate_ns:7.0f}x"
    )
    print(
        f"  machine bound for this kernel: {bound / 1e6:.0f} M node-steps/s "
        f"({sines:.2f} sines at {bounds['sine_fast'] / 1e9:.2f} G/s and "
        f"{rk4_bytes_per_node_step(system):.0f} B at {bandwidth / 1e9:.1f} GB/s, the triad "
        f"on the kernel's {8 * working_set / 2**20:.1f} MB working set, per node-step); "
        f"reached {100 * rate[False] / bound:.0f}% without statistics"
    )
    return rate[True]


def stiff(repeats: int, quick: bool, nonstiff_rate: float | None) -> None:
    system = build("pegase2869", "realistic")
    n, src = system.n_nodes, source_of(system)
    noise = LevyNoise(sigma=0.01, skewness=-0.15, kurtosis=0.4, tau0=1.0)
    dt = 0.01
    # accuracy at dt: common random numbers against dt/4
    span, burn = (6.0, 2.0) if quick else (12.0, 2.0)
    kw = dict(duration=span, burn_in=burn, realisations=8, seed=3, scheme="ros34pw2")
    fine = simulate(system, noise, [src], dt=dt / 4, sample_every=4, **kw)
    coarse = simulate(system, noise, [src], dt=dt, noise_substeps=4, **kw)
    err = np.abs(coarse.variance / fine.variance - 1.0)
    # throughput of ROS34PW2 at dt, R = 64
    steps = 60 if quick else 200

    def ours(k):
        return simulate(
            system, noise, [src], dt=dt, duration=k * dt, realisations=R, seed=1, scheme="ros34pw2"
        )

    ours(12)
    _, cpu = median_time(lambda: ours(steps), repeats)
    _, setup = median_time(lambda: ours(12), repeats)
    ros = (steps - 12) * dt * R / (cpu - setup)
    # explicit RK4 at its stability limit (the exact spectral limit from the largest
    # eigenvalues of the Jacobian, which is looser than the local bound)
    local = rk4_stability_limit(system)
    jac = jacobian(system)
    mu = sp.linalg.eigs(jac, k=6, which="LM", return_eigenvectors=False, tol=1e-6)
    exact = float(np.min(rk4_step_limit(mu)))
    h = max(local, exact)
    rk_steps = 40 if quick else 100
    d0 = np.zeros((n, R))
    propagate(system, d0, dt=h, n_steps=2)
    _, cpu_rk = median_time(lambda: propagate(system, d0, dt=h, n_steps=rk_steps), repeats)
    rk4 = rk_steps * h * R / cpu_rk
    with threadpool_limits(limits=1):
        span_ivp = 0.05 if quick else 0.2
        bdf = statistics.median(
            ivp_rate(system, "BDF", span_ivp, 1e-3, 1e-8, True, seed=k) for k in range(repeats)
        )
    print(f"\n[pegase2869, realistic, N={n}, R={R}, tau0=1 s]")
    print(
        f"  ROS34PW2 at dt={dt}: kappa2 error vs dt/4 (common random numbers, {span - burn:g} s"
        f" x 8 real.): median {100 * np.median(err):.2f}%, max {100 * err.max():.2f}%"
    )
    print(f"  gridnoise ROS34PW2 + statistics : {ros:10.3g} simulated s x realisations / CPU s")
    ros_ns = ros / dt * n  # node-steps per CPU second
    fraction = "" if nonstiff_rate is None else f", {ros_ns / nonstiff_rate:.3f} of the non-stiff"
    print(
        f"  ROS34PW2 at dt={dt}: {ros_ns / 1e6:.2f} M node-steps/s per core{fraction}"
        " RK4 kernel's rate (pegase2869 homogeneous, this run)"
    )
    print(
        f"  explicit RK4 at its limit {h:.2e} s (local bound {local:.2e} s, spectral "
        f"{exact:.2e} s): {rk4:10.3g}   (extrapolated from {rk_steps} steps)"
    )
    print(
        f"  solve_ivp BDF (sparse analytic Jacobian, rtol 1e-3), per realisation: {bdf:10.3g}"
        f"   (extrapolated from {span_ivp:g} s x 1 realisation)"
    )
    print(
        f"  ratio vs explicit RK4: {ros / rk4:8.0f}x (target >= 100x); "
        f"vs solve_ivp BDF: {ros / bdf:6.0f}x (target >= 10x)"
    )


def threads(repeats: int, quick: bool) -> None:
    """Wall-clock speed-up of ``simulate(threads=2)``; 2 processes x 1 thread vs 1 x 2."""
    from concurrent.futures import ProcessPoolExecutor

    system = build("pegase2869", "homogeneous")
    n, src = system.n_nodes, source_of(system)
    steps = 300 if quick else 1000
    job = dict(dt=DT, duration=steps * DT, realisations=R, scheme="rk4")

    def run(k: int, seed: int = 1, th: int = 1, r: int = R):
        return simulate(
            system,
            NOISE,
            [src],
            **dict(job, duration=k * DT, realisations=r),
            seed=seed,
            threads=th,
        )

    run(10)
    run(10, r=R // 2)
    rate = {}
    # "half": one thread's share as simulate(threads=2) runs it, R/2 columns in arrays of
    # its own, alone on one thread
    for key, th, r in ((1, 1, R), (2, 2, R), ("half", 1, R // 2)):
        wall = median_time(lambda t=th, r=r: run(steps, th=t, r=r), repeats)[0]
        setup = median_time(lambda t=th, r=r: run(10, th=t, r=r), repeats)[0]
        rate[key] = n * r * (steps - 10) / (wall - setup)
    n_jobs = 4
    with ProcessPoolExecutor(
        2, mp_context=multiprocessing.get_context("spawn")
    ) as pool:  # warm: compile caches loaded in both
        list(pool.map(_one_job, [(steps // 10, 0)] * 2))
        w0 = time.perf_counter()
        list(pool.map(_one_job, [(steps, seed) for seed in range(n_jobs)]))
        two_workers = time.perf_counter() - w0
    w0 = time.perf_counter()
    for seed in range(n_jobs):
        run(steps, seed=seed, th=2)
    one_worker = time.perf_counter() - w0
    w0 = time.perf_counter()
    for seed in range(n_jobs):
        run(steps, seed=seed)
    sequential = time.perf_counter() - w0  # one process, one thread, one job after another
    # the threads' split in two processes: R/2 realisations each, both at once (started
    # together), each timed in its process as the threads' rate is (long run - set-up)
    with (
        multiprocessing.get_context("spawn").Manager() as manager,
        ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool,
    ):
        barrier = manager.Barrier(2)
        shares = list(pool.map(_share_rate, [(steps, R // 2, barrier, repeats)] * 2))
        # the two cores without the split: two processes of R realisations each, at once
        wholes = list(pool.map(_share_rate, [(steps, R, barrier, repeats)] * 2))
    split = sum(shares)
    unsplit = sum(wholes)
    print(f"\n[threads, pegase2869 homogeneous RK4 + statistics, R={R}, wall clock]")
    print(
        f"  1 thread {rate[1] / 1e6:.1f}, 2 threads {rate[2] / 1e6:.1f} M node-steps/s: "
        f"{rate[2] / rate[1]:.2f}x (target >= 1.8x)"
    )
    print(
        f"  the bound: a thread's share ({R // 2} realisations, its own arrays) alone on one "
        f"thread {rate['half'] / 1e6:.1f} M, {rate['half'] / rate[1]:.2f} of the {R}-column "
        f"rate: 2 threads at most {2 * rate['half'] / rate[1]:.2f}x"
    )
    print(
        f"  the same split in 2 processes at once ({R // 2} realisations each): "
        f"{split / 1e6:.1f} M node-steps/s, {split / rate[1]:.2f}x one thread; in 2 threads "
        f"{rate[2] / rate[1]:.2f}x (what threads lose that processes do not)"
    )
    print(
        f"  2 processes at once with {R} realisations each (no split): {unsplit / 1e6:.1f} M "
        f"node-steps/s, {unsplit / rate[1]:.2f}x one thread; the split to {R // 2} costs "
        f"{100 * (1 - split / unsplit):.0f}% of that (the same work in rows half as long)"
    )
    print(
        f"  {n_jobs} jobs: 2 processes x 1 thread {two_workers:.1f} s, 1 process x 2 threads "
        f"{one_worker:.1f} s -> the sweep default (a single-threaded worker per core) "
        f"{'is' if two_workers <= one_worker else 'is NOT'} the faster "
        f"({one_worker / two_workers:.2f}x)"
    )
    print(
        f"  the machine's two-core scaling: the {n_jobs} jobs one after another on one thread "
        f"{sequential:.1f} s, {sequential / two_workers:.2f}x slower than on 2 processes "
        f"(independent processes share the L3, memory and clocks that threads share)"
    )


NOISE = LevyNoise(sigma=0.01, skewness=-0.15, kurtosis=0.4, tau0=1.0)


def _one_job(args: tuple[int, int]) -> float:
    """One single-threaded pegase2869 job of ``steps`` steps (a sweep worker's job)."""
    steps, seed = args
    system = _pegase()
    res = simulate(
        system,
        NOISE,
        [source_of(system)],
        dt=DT,
        duration=steps * DT,
        realisations=R,
        seed=seed,
        scheme="rk4",
    )
    return res.wall_time


def _share_rate(args) -> float:
    """Node-steps/s of ``r`` realisations (a thread's share, or all R) in this process.

    The median over ``repeats`` of a ``steps``-step run minus a 10-step one, each pair
    started at a barrier shared with the other process of the pair.
    """
    steps, r, barrier, repeats = args
    system = _pegase()
    src = [source_of(system)]

    def run(k: int) -> float:
        w0 = time.perf_counter()
        simulate(system, NOISE, src, dt=DT, duration=k * DT, realisations=r, seed=1, scheme="rk4")
        return time.perf_counter() - w0

    run(10)
    rates = []
    for _ in range(repeats):
        barrier.wait()
        long = run(steps)
        barrier.wait()
        short = run(10)
        rates.append(system.n_nodes * r * (steps - 10) / (long - short))
    return statistics.median(rates)


@functools.lru_cache(maxsize=1)
def _pegase() -> SwingSystem:
    return build("pegase2869", "homogeneous")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    parser.add_argument("--repeats", type=int, default=3, help="repeats per figure (median)")
    parser.add_argument("--only", choices=["bounds", "nonstiff", "stiff", "threads"], default=None)
    parser.add_argument(
        "--grids", default="case118,pegase2869,gb", help="grids of the non-stiff section"
    )
    args = parser.parse_args(argv)
    bounds = machine_bounds(args.repeats)
    print("[machine, one core]")
    print(f"  CPU: {cpu()}; load average {os.getloadavg()[0]:.2f} (1 min)")
    print(
        f"  fast sine (numba polynomial): {bounds['sine_fast'] / 1e9:.2f} G/s; "
        f"libm sin: {bounds['sine_libm'] / 1e9:.2f} G/s"
    )
    print(f"  triad bandwidth: {bounds['bw_dram'] / 1e9:.1f} GB/s (64 MB arrays, DRAM)")
    rates = {}
    if args.only in (None, "nonstiff", "stiff"):
        names = args.grids.split(",") if args.only != "stiff" else ["pegase2869"]
        for name in names:
            rates[name] = nonstiff(name, args.repeats, args.quick, bounds)
    if args.only in (None, "stiff"):
        stiff(args.repeats, args.quick, rates.get("pegase2869"))
    if args.only in (None, "threads"):
        threads(args.repeats, args.quick)
    print(f"\n  load average at the end: {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
