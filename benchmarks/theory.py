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

Run: ``python benchmarks/theory.py`` (pegase2869 and pegase9241; ~5 min on 2 cores).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _machine import cpu  # noqa: E402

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", default="pegase2869,pegase9241")
    parser.add_argument(
        "--source", type=int, default=None, help="source node (default: first generator)"
    )
    parser.add_argument("--cumulants", default="", help="grids for stationary_cumulants timings")
    args = parser.parse_args()
    print(f"CPU: {cpu()}")
    for name in filter(None, args.grids.split(",")):
        bench_green(name, args.source)
    for name in filter(None, args.cumulants.split(",")):
        bench_cumulants(name)


if __name__ == "__main__":
    main()
