"""Clustered source placement (``sources: {placement: clustered, radius: R}``).

A clustered draw puts its sources in one region: a random centre among the eligible
candidate buses, then ``n_sources`` distinct candidates within ``radius`` hops of it.
Hops count branches of the prepared grid (a branch a Kron reduction made is one hop).
Uniform draws are :func:`gridnoise.jobs.noise.draw_sources`.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from gridnoise.config import ConfigError
from gridnoise.grids import Grid

__all__ = [
    "adjacency",
    "clustered_centres",
    "clustered_draw",
    "clustered_sets",
    "draw_clustered",
    "hop_distances",
    "near_counts",
]

_CHUNK = 512  # rows of hop distances computed at once (512 x N float64)


def adjacency(grid: Grid) -> sp.csr_matrix:
    """The unweighted, symmetric bus adjacency of the grid's branches, CSR."""
    n, e = grid.n_buses, grid.edges
    ones = np.ones(2 * len(e))
    rows, cols = np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])
    return sp.csr_matrix((ones, (rows, cols)), shape=(n, n))


def hop_distances(adj: sp.csr_matrix, sources, radius: int) -> np.ndarray:
    """Hop distances from each of ``sources`` to every bus, ``inf`` beyond ``radius``.

    Returns
    -------
    ndarray, shape (len(sources), N)
    """
    return np.atleast_2d(
        dijkstra(adj, directed=False, unweighted=True, indices=sources, limit=radius + 0.5)
    )


def clustered_centres(adj: sp.csr_matrix, candidates: np.ndarray, radius: int, size: int):
    """Candidates with at least ``size`` candidates (themselves included) within ``radius``.

    Returns
    -------
    centres : ndarray of int
        The eligible centres, ascending.
    most : int
        The largest number of candidates within ``radius`` of any candidate.
    """
    counts = near_counts(adj, candidates, radius)
    return candidates[counts >= size], int(counts.max(initial=0))


def near_counts(adj: sp.csr_matrix, candidates: np.ndarray, radius: int) -> np.ndarray:
    """How many candidates (itself included) lie within ``radius`` hops of each candidate."""
    counts = np.zeros(len(candidates), dtype=np.int64)
    for lo in range(0, len(candidates), _CHUNK):
        dist = hop_distances(adj, candidates[lo : lo + _CHUNK], radius)
        counts[lo : lo + _CHUNK] = np.isfinite(dist[:, candidates]).sum(axis=1)
    return counts


def clustered_sets(sizes: np.ndarray, params: dict) -> int:
    """At most how many different clustered placements of ``n_sources`` buses there are:
    the sets within reach of each eligible centre (``sizes``: candidates near each),
    summed (sets that two centres reach count twice)."""
    from gridnoise.contract import N_SOURCES

    m = int(params[N_SOURCES])
    return sum(math.comb(int(n), m) for n in sizes)


def draw_clustered(
    rng: np.random.Generator,
    k: int,
    params: dict,
    *,
    candidates: np.ndarray,
    centres: np.ndarray,
    adj: sp.csr_matrix,
    radius: int,
) -> tuple:
    """The k-th clustered placement: ``n_sources`` candidates within ``radius`` hops of a
    random centre (bus indices, sorted).

    The centre is drawn first, then a permutation prefix of the candidates within the
    radius (ascending bus index): with common random numbers across ``n_sources``
    (``nested``), the sources of a smaller M are among those of a larger M, in the same
    region, since the eligible centres are those of the largest M.
    """
    from gridnoise.contract import N_SOURCES

    m = int(params[N_SOURCES])
    centre = int(centres[rng.integers(len(centres))])
    near = candidates[np.isfinite(hop_distances(adj, [centre], radius)[0, candidates])]
    return tuple(sorted(int(c) for c in rng.permutation(near)[:m]))


def clustered_draw(grid: Grid, candidates: np.ndarray, n_sources, radius: int):
    """The draw function of ``placement: clustered`` for a RandomAxis, and its ``distinct``
    (:func:`clustered_sets`).

    Raises
    ------
    ConfigError
        Naming ``sources.radius`` and ``sources.n_sources`` when no candidate has the
        largest ``n_sources`` candidates within ``radius`` hops.
    """
    adj = adjacency(grid)
    candidates = np.asarray(candidates, dtype=np.int64)
    size = max(n_sources)
    counts = near_counts(adj, candidates, radius)
    centres, most = candidates[counts >= size], int(counts.max(initial=0))
    if not len(centres):
        raise ConfigError(
            f"sources.radius: no candidate bus of {grid.name} has {size} candidates "
            f"(sources.n_sources) within {radius} hops, at most {most}; raise "
            "sources.radius or lower sources.n_sources"
        )
    draw = functools.partial(
        draw_clustered, candidates=candidates, centres=centres, adj=adj, radius=radius
    )
    return draw, functools.partial(clustered_sets, counts[counts >= size])
