"""Synthetic grids for tests and teaching: ring, square lattice, random geometric graph."""

from __future__ import annotations

import numpy as np

from ._model import Grid, GridError
from ._pandapower import aggregate_edges

__all__ = ["ring", "square_lattice", "random_geometric"]


def _balanced_injections(n: int, scale: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p = rng.normal(0.0, scale, n) if scale > 0 else np.zeros(n)
    return p - p.mean()


def _synthetic(name, n, edges, b, power_scale, seed, coords, kind) -> Grid:
    e, w = aggregate_edges(edges[:, 0], edges[:, 1], np.full(len(edges), float(b)))
    if b <= 0:
        raise GridError(f"susceptance: must be positive (pu), got {b}")
    power = _balanced_injections(n, power_scale, seed)
    gens = power > 0
    return Grid(
        name=name,
        bus_numbers=np.arange(1, n + 1),
        edges=e,
        susceptance=w,
        power=power,
        is_generator=gens,
        gen_rating_mva=np.where(gens, 100.0 * np.abs(power), 0.0) + gens * 100.0,
        is_inverter=np.zeros(n, bool),
        load_mw=np.where(~gens, -100.0 * power, 0.0),
        base_mva=100.0,
        frequency_hz=50.0,
        coordinates=coords,
        metadata=dict(
            source=f"synthetic {kind}",
            licence="n/a",
            seed=seed,
            power_scale_pu=power_scale,
            slack_index=0,
            mismatch_pu=0.0,
        ),
    )


def ring(n: int, *, susceptance: float = 1.0, power_scale: float = 0.0, seed: int = 0) -> Grid:
    """A ring of ``n`` buses, each line of susceptance ``susceptance`` (pu).

    Injections are seeded Gaussian (std ``power_scale`` pu), balanced to zero sum.
    """
    if n < 3:
        raise GridError(f"n: a ring needs at least 3 buses, got {n}")
    i = np.arange(n)
    phi = 2 * np.pi * i / n
    return _synthetic(
        f"ring{n}",
        n,
        np.stack([i, (i + 1) % n], 1),
        susceptance,
        power_scale,
        seed,
        np.stack([np.cos(phi), np.sin(phi)], 1),
        "ring",
    )


def square_lattice(
    rows: int, cols: int, *, susceptance: float = 1.0, power_scale: float = 0.0, seed: int = 0
) -> Grid:
    """An open ``rows × cols`` square lattice (buses numbered row by row from 1)."""
    if rows < 1 or cols < 1 or rows * cols < 2:
        raise GridError(f"rows, cols: need at least two buses, got {rows}×{cols}")
    idx = np.arange(rows * cols).reshape(rows, cols)
    e = np.concatenate(
        [
            np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1),
            np.stack([idx[:-1].ravel(), idx[1:].ravel()], 1),
        ]
    )
    yy, xx = np.divmod(np.arange(rows * cols), cols)
    return _synthetic(
        f"lattice{rows}x{cols}",
        rows * cols,
        e,
        susceptance,
        power_scale,
        seed,
        np.stack([xx, yy], 1).astype(float),
        "square lattice",
    )


def random_geometric(
    n: int,
    radius: float | None = None,
    *,
    susceptance: float = 1.0,
    power_scale: float = 0.0,
    seed: int = 0,
) -> Grid:
    """A seeded random geometric graph in the unit square, made connected.

    Buses within ``radius`` are joined (default ``sqrt(2.5 ln n / (π n))``, above the
    connectivity threshold); remaining components are joined to their nearest neighbour.
    """
    if n < 2:
        raise GridError(f"n: need at least 2 buses, got {n}")
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2))
    r = radius if radius is not None else np.sqrt(2.5 * np.log(n) / (np.pi * n))
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    i, j = np.nonzero(np.triu(d < r, 1))
    edges = [np.stack([i, j], 1)]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    while True:
        e = np.concatenate(edges)
        k, lab = connected_components(
            coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)), directed=False
        )
        if k == 1:
            break
        a, b = np.flatnonzero(lab == 0), np.flatnonzero(lab != 0)
        sub = d[np.ix_(a, b)]
        p, q = np.unravel_index(np.argmin(sub), sub.shape)
        edges.append(np.array([[a[p], b[q]]]))
    return _synthetic(
        f"rgg{n}s{seed}",
        n,
        np.concatenate(edges),
        susceptance,
        power_scale,
        seed,
        xy,
        "random geometric graph",
    )
