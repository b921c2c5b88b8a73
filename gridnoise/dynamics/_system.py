"""The swing-equation system: a frozen, validated bundle of plain arrays.

The integrator advances the angle deviations δ_i = θ_i − θ⁰_i from an operating point
θ⁰ of the lossless power flow (paper `eq:powerflow`) under the swing equations
(paper `eq:generators`),

    m_i θ̈_i + d_i θ̇_i = P_i + δP_i(t) − Σ_j B_ij sin(θ_i − θ_j),

with first-order nodes (m_i = 0: d_i θ̇_i = ...) where a node has no inertia, or under
their linearisation about θ⁰ (paper `eq:swinglin`), M δθ̈ + D δθ̇ = δP − L δθ.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

logger = logging.getLogger(__name__)

__all__ = ["SwingSystem"]


def _frozen(values, dtype, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    arr = np.array(values, dtype=dtype, copy=True)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} has shape {arr.shape}, expected {shape}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class SwingSystem:
    """Swing equations of a lossless grid about an operating point (`eq:generators`).

    Parameters
    ----------
    edges : array_like of int, shape (E, 2)
        Line end points as node indices 0..N−1 (no self-loops).
    susceptance : array_like, shape (E,)
        Line susceptances B_ij (pu).
    power : array_like, shape (N,)
        Net injections P_i (pu), balanced by the operating point.
    inertia : array_like, shape (N,)
        m_i ≥ 0 (pu·s²); m_i = 0 makes node i first order.
    damping : array_like, shape (N,)
        d_i > 0 (pu·s).
    theta0 : array_like, shape (N,)
        Operating point θ⁰ (rad), a solution of `eq:powerflow` with every line's
        |θ⁰_i − θ⁰_j| < π/2.

    Raises
    ------
    ValueError
        On a wrong shape, a non-finite value, m < 0, d ≤ 0, an edge outside 0..N−1 or a
        self-loop, or a line at or beyond π/2 at θ⁰.

    Examples
    --------
    >>> import numpy as np
    >>> ring = SwingSystem(edges=[[0, 1], [1, 2], [2, 0]], susceptance=[1.0, 1.0, 1.0],
    ...                    power=[0.0, 0.0, 0.0], inertia=[1.0, 1.0, 0.0],
    ...                    damping=[0.5, 0.5, 0.5], theta0=[0.0, 0.0, 0.0])
    >>> ring.n_nodes, ring.n_edges, ring.second_order.tolist()
    (3, 3, [True, True, False])
    """

    edges: np.ndarray
    susceptance: np.ndarray
    power: np.ndarray
    inertia: np.ndarray
    damping: np.ndarray
    theta0: np.ndarray

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        edges = np.array(self.edges, dtype=np.int64, copy=True).reshape(-1, 2)
        edges.setflags(write=False)
        set_(self, "edges", edges)
        n = np.asarray(self.power).shape[0] if np.ndim(self.power) == 1 else -1
        if n < 2:
            raise ValueError(
                f"power must be a vector of N >= 2 injections, got shape {np.shape(self.power)}"
            )
        set_(self, "susceptance", _frozen(self.susceptance, float, "susceptance", (len(edges),)))
        for name in ("power", "inertia", "damping", "theta0"):
            set_(self, name, _frozen(getattr(self, name), float, name, (n,)))
        _check_edges(edges, n)
        if np.any(self.inertia < 0.0):
            raise ValueError(f"inertia must be >= 0, got min {self.inertia.min()!r}")
        if np.any(self.damping <= 0.0):
            raise ValueError(f"damping must be > 0, got min {self.damping.min()!r}")
        worst = float(np.max(np.abs(self.edge_delta0), initial=0.0))
        if worst >= math.pi / 2:
            raise ValueError(
                f"operating point has a line at |θ⁰_i − θ⁰_j| = {worst:.4f} "
                f"rad >= π/2: not a stable synchronous state"
            )

    @classmethod
    def from_grid(cls, grid, theta0, inertia, damping) -> SwingSystem:
        """Build from a prepared grid (``edges``, ``susceptance``, ``power``) and θ⁰, m, d.

        Parameters
        ----------
        grid : object
            Anything with ``edges`` (E, 2), ``susceptance`` (E,) pu and ``power`` (N,) pu,
            e.g. :class:`gridnoise.grids.Grid`.
        theta0 : array_like, shape (N,)
            Operating point (rad), e.g. ``solve_operating_point(grid).theta``.
        inertia, damping : array_like, shape (N,)
            m_i (pu·s²) and d_i (pu·s), e.g. from :func:`gridnoise.inertia.inertia_profile`.
        """
        return cls(
            edges=grid.edges,
            susceptance=grid.susceptance,
            power=grid.power,
            inertia=inertia,
            damping=damping,
            theta0=theta0,
        )

    @property
    def n_nodes(self) -> int:
        """Number of nodes N."""
        return len(self.power)

    @property
    def n_edges(self) -> int:
        """Number of lines E."""
        return len(self.edges)

    @cached_property
    def second_order(self) -> np.ndarray:
        """Boolean mask (N,) of the nodes with inertia (m_i > 0)."""
        return _readonly(self.inertia > 0.0)

    @cached_property
    def edge_delta0(self) -> np.ndarray:
        """Operating-point angle differences Δ⁰_e = θ⁰_i − θ⁰_j per line (rad), (E,)."""
        return _readonly(self.theta0[self.edges[:, 0]] - self.theta0[self.edges[:, 1]])

    @cached_property
    def edge_weight(self) -> np.ndarray:
        """Linearised line weights B_ij cos(θ⁰_i − θ⁰_j) (pu), (E,): the Laplacian's."""
        return _readonly(self.susceptance * np.cos(self.edge_delta0))

    @cached_property
    def laplacian(self) -> sp.csr_matrix:
        """Cos-weighted Laplacian L at θ⁰ (definition under ``eq:swinglin``), CSR, pu."""
        i, j = self.edges.T
        w = self.edge_weight
        n = self.n_nodes
        off = sp.coo_matrix(
            (np.concatenate([-w, -w]), (np.concatenate([i, j]), np.concatenate([j, i]))),
            shape=(n, n),
        )
        lap = (off + sp.diags(np.bincount(i, w, n) + np.bincount(j, w, n))).tocsr()
        lap.sum_duplicates()
        lap.sort_indices()
        return lap

    @cached_property
    def mismatch(self) -> np.ndarray:
        """Power-flow residual P_i − Σ_j B_ij sin(θ⁰_i − θ⁰_j) (pu), (N,)."""
        i, j = self.edges.T
        flow = self.susceptance * np.sin(self.edge_delta0)
        n = self.n_nodes
        return _readonly(self.power - np.bincount(i, flow, n) + np.bincount(j, flow, n))

    @cached_property
    def weighted_degree(self) -> np.ndarray:
        """Σ_j |L_ij| over j ≠ i, i.e. L_ii for positive weights (pu), (N,)."""
        i, j = self.edges.T
        w = np.abs(self.edge_weight)
        return _readonly(np.bincount(i, w, self.n_nodes) + np.bincount(j, w, self.n_nodes))


def locality_order(system: SwingSystem) -> np.ndarray:
    """Node order (new position → old index) of reverse Cuthill–McKee on the lines.

    The kernels scatter line flows into rows i and j; with nearby i and j (pegase2869:
    mean |i − j| 937 → 103) those rows stay in cache (+7% in RK4 throughput).
    """
    return reverse_cuthill_mckee(system.laplacian, symmetric_mode=True).astype(np.int64)


def permuted(system: SwingSystem, order: np.ndarray) -> SwingSystem:
    """The same system with node k of the result being node ``order[k]``.

    Lines are renumbered with i < j and sorted by (i, j), so consecutive lines share
    their first node.
    """
    inv = np.empty_like(order)
    inv[order] = np.arange(len(order))
    edges = np.sort(inv[system.edges], axis=1)
    rank = np.lexsort((edges[:, 1], edges[:, 0]))
    return SwingSystem(
        edges=edges[rank],
        susceptance=system.susceptance[rank],
        power=system.power[order],
        inertia=system.inertia[order],
        damping=system.damping[order],
        theta0=system.theta0[order],
    )


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def _check_edges(edges: np.ndarray, n: int) -> None:
    if len(edges) == 0:
        raise ValueError("the system has no lines")
    if edges.min() < 0 or edges.max() >= n:
        raise ValueError(f"an edge names a node outside 0..{n - 1}")
    if np.any(edges[:, 0] == edges[:, 1]):
        raise ValueError("an edge is a self-loop")
