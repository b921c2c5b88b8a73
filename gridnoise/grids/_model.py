"""The prepared grid model: buses, branches and injections in per-unit."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Grid", "GridError"]


class GridError(ValueError):
    """A grid cannot be loaded or prepared (bad name, unreadable file, inconsistent data)."""


def _frozen(a: np.ndarray | None, dtype=None) -> np.ndarray | None:
    if a is None:
        return None
    a = np.array(a, dtype=dtype, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Grid:
    """A lossless transmission grid ready for the swing equations (paper `eq:generators`).

    Buses are indexed ``0..N-1`` in the case's order; ``bus_numbers`` holds the case's own
    integer bus numbers (the ``node`` coordinate of every result).

    Attributes
    ----------
    name : str
        Case name (``case118``, ``pegase9241``, a file stem, ``ring20``, ...).
    bus_numbers : ndarray of int, shape (N,)
        The case's integer bus numbers, in the case's order.
    edges : ndarray of int, shape (E, 2)
        Branch end points as bus indices, ``i < j``, parallel branches already summed.
    susceptance : ndarray, shape (E,)
        Line susceptances ``B_ij = b_ij |V_i||V_j|`` in per-unit on ``base_mva`` (|V| = 1 pu,
        the DC model). Positive after preparation unless the case has series capacitors.
    power : ndarray, shape (N,)
        Net active-power injections ``P_i`` in pu (generation minus load minus shunt
        conductance, phase shifters as equivalent injections); balanced, ``sum(P) = 0``.
    is_generator : ndarray of bool, shape (N,)
        Bus hosts an in-service synchronous generator (or the external grid).
    gen_rating_mva : ndarray, shape (N,)
        Summed rating of the synchronous generators at the bus (MVA; MATPOWER ``PMAX``,
        or ``|PG|`` where a case gives none).
    is_inverter : ndarray of bool, shape (N,)
        Bus hosts inverter-connected static generation and no synchronous machine.
    load_mw : ndarray, shape (N,)
        Active load at the bus (MW), used by damping rules of the inertia profiles.
    base_mva : float
        System base power (MVA).
    frequency_hz : float
        Rated frequency (Hz).
    coordinates : ndarray, shape (N, 2) or None
        Bus coordinates where the case ships them (longitude/latitude or schematic x/y).
    metadata : dict
        Provenance, licence, citation, and every preparation step applied (balancing,
        Kron reductions, merges) with its numbers.
    rating_mva : ndarray, shape (E,)
        Branch rating, MVA: MATPOWER ``RATE_A`` (long-term), summed over merged parallel
        branches; NaN where the case gives none (``RATE_A = 0``, MATPOWER's "unlimited"),
        where one of the merged branches has none, and on branches a Kron reduction made or
        changed (an equivalent, not a line). Default (synthetic grids): all NaN.
    reversed_edges : ndarray of bool, shape (E,)
        Whether the case orients branch ``e`` from ``edges[e, 1]`` to ``edges[e, 0]`` (the
        first of merged parallel branches decides; Kron-made branches run ``i -> j``).
        See :attr:`lines`, :attr:`from_bus`, :attr:`to_bus`.
    is_renewable : ndarray of bool, shape (N,)
        Bus carries renewable feed-in: an in-service static generator (pandapower ``sgen``)
        of a shipped case, or, in a MATPOWER file with ``mpc.genfuel``, an in-service
        generator whose fuel is wind, solar, pv, wave or tidal (the fuel column then
        decides, not ``sgen``). The candidates of ``sources: {candidates: renewables}``.
        Default (synthetic grids): all False.
    """

    name: str
    bus_numbers: np.ndarray
    edges: np.ndarray
    susceptance: np.ndarray
    power: np.ndarray
    is_generator: np.ndarray
    gen_rating_mva: np.ndarray
    is_inverter: np.ndarray
    load_mw: np.ndarray
    base_mva: float = 100.0
    frequency_hz: float = 50.0
    coordinates: np.ndarray | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    rating_mva: np.ndarray | None = None
    reversed_edges: np.ndarray | None = None
    is_renewable: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.bus_numbers)
        obj = object.__setattr__
        obj(self, "bus_numbers", _frozen(self.bus_numbers, np.int64))
        obj(self, "edges", _frozen(np.asarray(self.edges).reshape(-1, 2), np.int64))
        obj(self, "susceptance", _frozen(self.susceptance, float))
        for name, dtype in [
            ("power", float),
            ("is_generator", bool),
            ("gen_rating_mva", float),
            ("is_inverter", bool),
            ("load_mw", float),
        ]:
            arr = _frozen(getattr(self, name), dtype)
            if arr.shape != (n,):
                raise GridError(
                    f"grid {self.name!r}: {name} has shape {arr.shape}, expected ({n},)"
                )
            obj(self, name, arr)
        flags = np.zeros(n, bool) if self.is_renewable is None else self.is_renewable
        obj(self, "is_renewable", _frozen(flags, bool))
        if self.is_renewable.shape != (n,):
            raise GridError(
                f"grid {self.name!r}: is_renewable has shape {self.is_renewable.shape}, "
                f"expected ({n},)"
            )
        obj(self, "coordinates", _frozen(self.coordinates, float))
        if len(self.susceptance) != len(self.edges):
            raise GridError(
                f"grid {self.name!r}: {len(self.edges)} edges but "
                f"{len(self.susceptance)} susceptances"
            )
        e = len(self.edges)
        for name, dtype, default in [
            ("rating_mva", float, np.nan),
            ("reversed_edges", bool, False),
        ]:
            value = getattr(self, name)
            arr = _frozen(np.full(e, default, dtype) if value is None else value, dtype)
            if arr.shape != (e,):
                raise GridError(
                    f"grid {self.name!r}: {name} has shape {arr.shape}, expected ({e},)"
                )
            obj(self, name, arr)
        if len(self.edges) and (self.edges.min() < 0 or self.edges.max() >= n):
            raise GridError(f"grid {self.name!r}: an edge names a bus index outside 0..{n - 1}")

    @property
    def n_buses(self) -> int:
        """Number of buses N."""
        return len(self.bus_numbers)

    @property
    def n_branches(self) -> int:
        """Number of (merged) branches E."""
        return len(self.edges)

    @property
    def lines(self) -> np.ndarray:
        """Branch end points ``(from, to)`` as bus indices, oriented as in the case, (E, 2).

        The rows of :attr:`edges` in the same order, with ``reversed_edges`` swapped: a
        flow ``F_e > 0`` runs from ``lines[e, 0]`` to ``lines[e, 1]``.
        """
        out = self.edges.copy()
        out[self.reversed_edges] = out[self.reversed_edges, ::-1]
        return out

    @property
    def from_bus(self) -> np.ndarray:
        """Case bus number of each branch's from end (:attr:`lines`), (E,)."""
        return self.bus_numbers[self.lines[:, 0]]

    @property
    def to_bus(self) -> np.ndarray:
        """Case bus number of each branch's to end (:attr:`lines`), (E,)."""
        return self.bus_numbers[self.lines[:, 1]]

    @property
    def n_generators(self) -> int:
        """Number of buses with synchronous generation."""
        return int(self.is_generator.sum())

    def candidate_buses(self, kind: str = "all") -> np.ndarray:
        """Indices of the buses ``sources: {candidates: kind}`` draws from, ascending.

        ``all``; ``generators`` (synchronous or inverter-connected generation); ``loads``
        (buses with a nonzero load, :attr:`load_mw`, generation there or not; a
        zero-injection busbar is none); ``renewables`` (:attr:`is_renewable`);
        ``legacy_loads`` (buses without generation, zero-injection ones included: what
        ``loads`` meant in stores begun before it meant buses with load).

        Raises
        ------
        GridError
            For another ``kind``.
        """
        masks = {
            "all": np.ones(self.n_buses, bool),
            "generators": self.is_generator | self.is_inverter,
            "loads": self.load_mw != 0,
            "renewables": self.is_renewable,
            "legacy_loads": ~self.is_generator & ~self.is_inverter,
        }
        if kind not in masks:
            raise GridError(f"candidates: {kind!r} is not one of {', '.join(masks)}")
        return np.flatnonzero(masks[kind])

    def susceptance_laplacian(self):
        """The susceptance-weighted Laplacian (the DC power-flow matrix ``B``), CSR, pu."""
        from gridnoise.network import laplacian

        return laplacian(self.n_buses, self.edges, self.susceptance)

    def index_of(self, bus_numbers) -> np.ndarray:
        """Bus indices of the given case bus numbers.

        Raises
        ------
        GridError
            If a bus number is not in the grid.
        """
        lookup = {int(b): i for i, b in enumerate(self.bus_numbers)}
        try:
            return np.array([lookup[int(b)] for b in np.atleast_1d(bus_numbers)], dtype=np.int64)
        except KeyError as exc:
            raise GridError(f"grid {self.name!r} has no bus number {exc.args[0]}") from None

    def replace(self, **changes) -> Grid:
        """A copy with some fields replaced (metadata merged, not replaced)."""
        from dataclasses import replace

        meta = dict(self.metadata)
        meta.update(changes.pop("metadata", {}))
        return replace(self, metadata=meta, **changes)
