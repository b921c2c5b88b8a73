"""Graph connectivity and hop distances (number of branches) between buses."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from ._checks import _as_edges, _as_indices

__all__ = ["connected_components", "hop_distances", "is_connected", "nearest_source_distance"]


def connected_components(n: int, edges) -> tuple[int, np.ndarray]:
    """Connected components of the graph with ``n`` buses and the given edges.

    Returns
    -------
    n_components : int
    labels : ndarray of int, shape (N,)
        Component label of each bus, ``0 .. n_components - 1``.
    """
    return csgraph.connected_components(_adjacency(n, edges), directed=False)


def is_connected(n: int, edges) -> bool:
    """Whether the graph with ``n >= 1`` buses and the given edges is connected."""
    return connected_components(n, edges)[0] == 1


def hop_distances(n: int, edges, sources) -> np.ndarray:
    """Geodesic (hop) distances from each source to every bus.

    Parameters
    ----------
    n : int
        Number of buses.
    edges : array_like of int, shape (E, 2)
        Edge list (direction and multiplicity ignored).
    sources : array_like of int, shape (S,)
        Source bus indices.

    Returns
    -------
    ndarray of int64, shape (S, N)
        Number of lines on a shortest path (breadth-first search); -1 where a bus
        is unreachable.
    """
    src = _as_indices(n, sources, "sources")
    dist = csgraph.shortest_path(
        _adjacency(n, edges), method="D", directed=False, unweighted=True, indices=src
    )
    return _int_distances(dist.reshape(src.size, n))


def nearest_source_distance(n: int, edges, sources) -> np.ndarray:
    """Hops from every bus to its nearest source (multi-source breadth-first search).

    Returns
    -------
    ndarray of int64, shape (N,)
        0 on sources, -1 where no source is reachable.
    """
    src = _as_indices(n, sources, "sources")
    e = _as_edges(n, edges)
    hub = np.column_stack([np.full(src.size, n), src])
    dist = csgraph.shortest_path(
        _adjacency(n + 1, np.vstack([e, hub])),
        method="D",
        directed=False,
        unweighted=True,
        indices=[n],
    )[0, :n]
    return _int_distances(dist - 1.0)


def _adjacency(n: int, edges) -> sp.csr_matrix:
    e = _as_edges(n, edges)
    ones = np.ones(e.shape[0])
    return sp.csr_matrix((ones, (e[:, 0], e[:, 1])), shape=(n, n))


def _int_distances(dist: np.ndarray) -> np.ndarray:
    out = np.full(dist.shape, -1, dtype=np.int64)
    finite = np.isfinite(dist)
    out[finite] = np.rint(dist[finite]).astype(np.int64)
    return out
