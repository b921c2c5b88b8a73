"""Bus positions for maps: the case's own coordinates, or a spectral drawing of the graph.

:func:`bus_layout` returns ``Grid.coordinates`` where the case ships them, and otherwise
the spectral layout of Koren (2005): the two lowest non-trivial solutions of the
generalised eigenproblem ``L u = λ D u`` of the *unweighted* graph Laplacian ``L`` and
its degree matrix ``D`` (the Fiedler vector and the next one of the random-walk
Laplacian). Unweighted, because line susceptances span orders of magnitude and would
fold the stiff lines onto points. No graph library needed.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gridnoise.contract import MAP_VARIABLES, VARIABLES

__all__ = ["MAP_VARIABLES", "bus_layout", "map_variables", "spectral_layout"]


def spectral_layout(n: int, edges) -> np.ndarray:
    """Spectral drawing of a connected graph, shape (N, 2), scaled to unit variance.

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : array_like of int, shape (E, 2)
        Node index pairs.

    Examples
    --------
    >>> xy = spectral_layout(8, [(i, (i + 1) % 8) for i in range(8)])  # a ring: a circle
    >>> r = np.hypot(*xy.T)
    >>> bool(np.ptp(r) < 1e-6 * r.mean())
    True
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if n < 3:
        return np.column_stack([np.arange(n, dtype=float), np.zeros(n)])
    adj = sp.coo_matrix(
        (np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)
    ).tocsr()
    adj.data[:] = 1.0  # parallel lines count once
    deg = np.asarray(adj.sum(axis=1)).ravel()
    deg = np.where(deg > 0, deg, 1.0)
    # symmetric form: D^{-1/2} L D^{-1/2} v = λ v, u = D^{-1/2} v
    s = sp.diags(1.0 / np.sqrt(deg))
    norm = sp.identity(n) - s @ adj @ s
    if n <= 400:
        _, vecs = np.linalg.eigh(norm.toarray())
        v = vecs[:, 1:3]
    else:
        _, vecs = spla.eigsh(norm.tocsc(), k=3, sigma=-1e-3, which="LM", v0=np.ones(n) / np.sqrt(n))
        v = vecs[:, 1:3]
    xy = v / np.sqrt(deg)[:, None]
    xy -= xy.mean(axis=0)
    return xy / xy.std(axis=0).clip(min=1e-300)


def bus_layout(grid) -> np.ndarray:
    """Map positions of the buses of a grid, shape (N, 2).

    The case's coordinates (``Grid.coordinates``) where they exist and are finite,
    else :func:`spectral_layout` of its branch graph.
    """
    xy = getattr(grid, "coordinates", None)
    if xy is not None and np.shape(xy) == (grid.n_buses, 2) and np.all(np.isfinite(xy)):
        return np.asarray(xy, dtype=float)
    return spectral_layout(grid.n_buses, grid.edges)


def map_variables(grid) -> dict:
    """The map of a grid as store variables ``{name: (dims, values, attrs)}``.

    ``bus_x``, ``bus_y`` over ``node`` (:func:`bus_layout`; unitless), ``branch_from``,
    ``branch_to`` over ``branch`` (positions on ``node`` of each branch's ends).
    """
    xy = bus_layout(grid)
    values = {
        "bus_x": xy[:, 0],
        "bus_y": xy[:, 1],
        "branch_from": grid.edges[:, 0].astype(np.int64),
        "branch_to": grid.edges[:, 1].astype(np.int64),
    }
    return {
        name: (VARIABLES[name].dims, values[name], VARIABLES[name].attrs())
        for name in MAP_VARIABLES
    }
