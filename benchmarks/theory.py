"""Benchmark of the theory engine: G2, G3, G4 from one source on real grids.

Prints, per grid, the time of the dense eigensolve and of the heat-kernel quadrature of
``G_p(source, i)`` for every node i (each order alone, and the three together from one
set of heat-kernel rows), the time of the sparse route (shifted sparse solves, no
eigensolve) with its deviation from the dense one, against the cost of the brute-force
modal sum
``sum_{alpha_1..alpha_p} prod u u / (lambda_1 + .. + lambda_p)`` extrapolated from small N.

The brute force is the best direct evaluation (BLAS): all nodes at once cost
O(N^{p+1}) (one matrix product for p = 2, a (K, K, K) kernel contraction for p = 3,
N of them for p = 4); it is
timed at a few small N, ``c = t / N^{p+1}`` taken at the largest and extrapolated.

Optionally (``--cumulants``) times :func:`gridnoise.theory.stationary_cumulants` on the
grids for the ``kuramoto``, ``homogeneous`` and ``realistic`` inertia profiles.

By default (``--fig3 configs/fig3.yaml``; issue #11) it times, single-threaded as sweep
jobs run, on the config's grid (GB, 2,155 buses after merging) and inertia profile: one
dense N x N matmul (``np.dot`` of random float64 matrices, median of repeats), the
eigendecomposition with each LAPACK driver (``evd``, ``evr``, ``numpy.linalg.eigh``), the
theory per source at tau0 = 0.2 s (one source, and 120 at once as a Fig. 3 job computes
them, at the jobs' tolerance) with its ratio to the matmul, and the whole 120-source
theory of Fig. 3 (every tau0 of the config).

Run: ``python benchmarks/theory.py`` (Fig. 3 part, ~5 min on 2 cores);
``python benchmarks/theory.py --grids pegase2869,pegase9241`` for the Green's functions.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import scipy.linalg
from _machine import cpu  # noqa: E402
from threadpoolctl import threadpool_limits

from gridnoise import theory
from gridnoise.theory._green import DEFAULT_TOL as GREEN_TOL
from gridnoise.theory._green import heat_kernel_rule

BRUTE_SIZES = {2: (400, 800, 1600), 3: (80, 120, 160), 4: (30, 45, 60)}


def _random_laplacian(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    W = np.triu(rng.uniform(0.5, 2.0, (n, n)) * (rng.uniform(size=(n, n)) < 0.3), 1)
    W[np.arange(n - 1), np.arange(1, n)] = 1.0
    W = W + W.T
    return np.diag(W.sum(axis=1)) - W


def brute_force_green(lam: np.ndarray, U: np.ndarray, source: int, p: int) -> np.ndarray:
    """The modal sum for all nodes by BLAS, O(N^{p+1}) (zero mode already removed).

    p = 2: one ``(N, K) @ (K, K)`` product; p = 3: the ``(K, K, K)`` kernel contracted with
    ``w`` three times; p = 4: the same for each value of the first mode index.
    """
    w = U * U[source]  # (N, K)
    k = lam.size
    if p == 2:
        return np.einsum("ia,ia->i", w @ (1.0 / (lam[:, None] + lam[None, :])), w)
    pair = lam[:, None, None] + lam[None, :, None] + lam[None, None, :]
    out = np.zeros(U.shape[0])
    for index in np.ndindex(*(k,) * (p - 3)):
        base = lam[list(index)].sum()
        weight = np.prod(w[:, list(index)], axis=1)
        inner = (w @ (1.0 / (base + pair)).reshape(k, k * k)).reshape(-1, k, k)
        out += weight * np.einsum("ibc,ib,ic->i", inner, w, w)
    return out


def brute_force_extrapolation(p: int, n_target: int) -> tuple[float, list[tuple[int, float]]]:
    """``t = c N^{p+1}`` from timings at small N (c from the largest); extrapolated seconds."""
    samples = []
    for n in BRUTE_SIZES[p]:
        lam, U = np.linalg.eigh(_random_laplacian(n))
        start = time.perf_counter()
        brute_force_green(lam[1:], U[:, 1:], 0, p)
        samples.append((n, time.perf_counter() - start))
    n_big, t_big = samples[-1]  # the largest N: least Python overhead per flop
    c = t_big / n_big ** (p + 1)
    return float(c * n_target ** (p + 1)), samples


def _laplacian(name: str):
    from gridnoise.grids import load_grid
    from gridnoise.operating_point import solve_operating_point

    grid = load_grid(name)
    return grid, solve_operating_point(grid).laplacian


def bench_green(name: str, source: int | None) -> None:
    grid, L = _laplacian(name)
    n = L.shape[0]
    src = int(np.flatnonzero(grid.is_generator)[0]) if source is None else source
    print(f"\n== {name}: N = {n} buses, nnz(L) = {L.nnz}, source node {src}")
    start = time.perf_counter()
    modes = theory.laplacian_modes(L)
    t_eig = time.perf_counter() - start
    lam = modes.eigenvalues
    print(
        f"eigensolve (dense eigh):      {t_eig:8.1f} s   lambda_2 = {lam[0]:.4g}, "
        f"lambda_N = {lam[-1]:.4g}, lambda_N/lambda_2 = {lam[-1] / lam[0]:.3g}"
    )
    alone = {}
    for p in (2, 3, 4):
        start = time.perf_counter()
        theory.green_function(modes, src, p)
        alone[p] = time.perf_counter() - start
    start = time.perf_counter()
    theory.green_functions(modes, src, (2, 3, 4))
    t_all = time.perf_counter() - start
    nodes = heat_kernel_rule(modes, (2, 3, 4), GREEN_TOL)[0].size
    print(f"quadrature ({nodes} heat-kernel rows, tol {GREEN_TOL:g}):")
    for p in (2, 3, 4):
        brute, samples = brute_force_extrapolation(p, n)
        fit = ", ".join(f"N={m}: {t:.3g} s" for m, t in samples)
        print(
            f"  G{p}: {alone[p]:8.2f} s   brute force O(N^{p + 1}) extrapolated: "
            f"{brute:10.3g} s  ({brute / 86400 / 365.25:.3g} years)  [{fit}]"
        )
    print(f"  G2+G3+G4 together:          {t_all:8.2f} s")
    print(f"TOTAL G2, G3, G4 with eigensolve (dense route): {t_eig + t_all:8.1f} s")
    start = time.perf_counter()
    sparse = theory.green_functions(L, src, (2, 3, 4), method="sparse")
    t_sparse = time.perf_counter() - start
    dense = theory.green_functions(modes, src, (2, 3, 4))
    dev = max(np.abs(sparse[p] - dense[p]).max() / abs(dense[p][src]) for p in (2, 3, 4))
    print(
        f"TOTAL G2, G3, G4, sparse route (no eigensolve): {t_sparse:8.1f} s   "
        f"max |sparse - dense| / G_p(i0,i0) = {dev:.1e}"
    )


def bench_cumulants(name: str) -> None:
    import gridnoise.inertia as inertia

    grid, L = _laplacian(name)
    src = int(np.flatnonzero(grid.is_generator)[0])
    print(f"\n== stationary_cumulants on {name} (N = {L.shape[0]}), source {src}")
    modes = None
    for profile in ("kuramoto", "homogeneous", "realistic"):
        m, d = getattr(inertia, profile)(grid)
        setup = 0.0
        kwargs = {}
        start = time.perf_counter()
        if profile == "realistic":
            kwargs["system"] = theory.state_space_modes(L, m, d)
        elif modes is None or profile == "kuramoto":
            kwargs["modes"] = modes = theory.laplacian_modes(L, None)
        else:
            kwargs["modes"] = modes
        setup = time.perf_counter() - start
        for tau0 in (0.1, 10.0):
            rates = {2: 2.0 / tau0, 3: 3 * 0.5 / tau0, 4: 4 * 1.0 / tau0}
            for tol in (1e-6, 1e-8):
                start = time.perf_counter()
                theory.stationary_cumulants(L, m, d, src, tau0, rates, tol=tol, **kwargs)
                print(
                    f"  {profile:12s} tau0 = {tau0:5g} s, tol {tol:g}: "
                    f"{time.perf_counter() - start:7.2f} s  (setup, once per grid/profile: {setup:.1f} s)"
                )


def _median_time(fn, repeats: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def _fmt(times: list[float]) -> str:
    return ", ".join(f"{t:.2f}" for t in times)


def bench_fig3(config: Path, repeats: int) -> None:
    """Matmul, eigendrivers, per-source and whole 120-source theory on Fig. 3's grid."""
    from gridnoise.config import parse_config
    from gridnoise.jobs._context import build_context
    from gridnoise.jobs.noise import THEORY_TOL, NoisePoint, _theory, noise_for

    cfg = parse_config(config.read_text())
    ctx = build_context(cfg)
    L = ctx.op.laplacian
    n = L.shape[0]
    label = cfg.inertia[0].name
    print(
        f"\n== {config.name}: {cfg.grid.spec}, N = {n} buses, inertia {label!r}, tol {THEORY_TOL:g}"
    )
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    matmul, mm_times = _median_time(lambda: np.dot(a, b), max(repeats, 3))
    print(f"dense {n} x {n} matmul (np.dot, float64):  {matmul:.3f} s  [{_fmt(mm_times)}]")
    dense = L.toarray()
    for name, solve in (
        ("evd (divide and conquer)", lambda: scipy.linalg.eigh(dense, driver="evd")),
        ("evr (MRRR)", lambda: scipy.linalg.eigh(dense, driver="evr")),
        ("numpy.linalg.eigh", lambda: np.linalg.eigh(dense)),
    ):
        med, times = _median_time(solve, repeats)
        lam, U = solve()
        orth = np.abs(U.T @ U - np.eye(n)).max()
        print(
            f"eigendecomposition {name:26s} {med:6.2f} s  [{_fmt(times)}]  |U^T U - I| = {orth:.1e}"
        )
    start = time.perf_counter()
    ctx.theory_cache(label)  # the modes every job of the context shares
    print(f"laplacian_modes (the jobs' shared modes):   {time.perf_counter() - start:6.2f} s")
    order = rng.permutation(ctx.candidates)
    points = {float(t): k for k, t in enumerate(cfg.noise.tau0)}

    def theory(tau0: float, sources) -> None:
        noise = noise_for(cfg, NoisePoint(tau0, points[tau0]))
        _theory(ctx, label, np.asarray(sources), noise, cfg.simulation.dt)

    one, one_times = _median_time(lambda: theory(0.2, order[:1]), repeats)
    print(
        f"theory, 1 source, tau0 = 0.2 s:   {one:6.2f} s  [{_fmt(one_times)}]  "
        f"= {one / matmul:.2f} matmuls"
    )
    total = 0.0
    for tau0 in sorted(points, reverse=True):
        start = time.perf_counter()
        theory(tau0, order[:120])
        took = time.perf_counter() - start
        total += took
        print(
            f"theory, 120 sources, tau0 = {tau0:g} s: {took:6.2f} s = {took / 120:.3f} s per "
            f"source = {took / 120 / matmul:.2f} matmuls per source"
        )
    print(f"Fig. 3's 120-source theory (all tau0): {total:.1f} s")
    start = time.perf_counter()
    np.dot(a, b)
    print(f"dense matmul again (load check): {time.perf_counter() - start:.3f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", default="", help="grids for the Green's function timings")
    parser.add_argument(
        "--source", type=int, default=None, help="source node (default: first generator)"
    )
    parser.add_argument("--cumulants", default="", help="grids for stationary_cumulants timings")
    parser.add_argument(
        "--fig3",
        default=str(Path(__file__).resolve().parents[1] / "configs" / "fig3.yaml"),
        help="config of the per-source theory timings ('' to skip)",
    )
    parser.add_argument("--repeats", type=int, default=3, help="repeats of each timing (median)")
    args = parser.parse_args()
    print(f"CPU: {cpu()}")
    if args.fig3:
        with threadpool_limits(limits=1):  # as sweep jobs run
            bench_fig3(Path(args.fig3), args.repeats)
    for name in filter(None, args.grids.split(",")):
        bench_green(name, args.source)
    for name in filter(None, args.cumulants.split(",")):
        bench_cumulants(name)


if __name__ == "__main__":
    main()
