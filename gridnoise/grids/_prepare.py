"""Preparation of a raw case: islands, balancing, bus merging, Kron reduction, checks."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gridnoise.options import KronMode

from ._model import Grid, GridError
from ._pandapower import aggregate_branches

__all__ = [
    "KronMode",
    "Preparation",
    "prepare",
    "check_islands",
    "check_definite",
    "merge_buses",
    "kron_reduce_grid",
    "balance",
]

log = logging.getLogger(__name__)

_ZERO = 1e-12  # |P| below this (pu) counts as a zero-injection bus


@dataclass(frozen=True)
class Preparation:
    """How a raw case is prepared for the swing equations.

    Parameters
    ----------
    kron : KronMode
        Kron reduction applied (default: the minimal one that removes the negative-reactance
        branches' zero-injection end buses, which makes every shipped case's Laplacian
        positive semi-definite).
    merge_below : float or None
        Merge buses joined by branches with ``|x| <`` this reactance (pu) before anything
        else (tames stiffness: GB has 70 branches with ``|x| < 1e-4``).
    """

    kron: KronMode = KronMode.NEGATIVE
    merge_below: float | None = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "kron", KronMode(self.kron))
        except ValueError:
            raise GridError(
                f"kron: {self.kron!r} is not one of {', '.join(m.value for m in KronMode)}"
            ) from None
        if self.merge_below is not None and not self.merge_below > 0:
            raise GridError(
                f"merge_below: must be a positive reactance (pu), got {self.merge_below}"
            )


def _subset(
    grid: Grid,
    keep: np.ndarray,
    edges: np.ndarray,
    b: np.ndarray,
    rating: np.ndarray,
    flipped: np.ndarray,
    **meta,
) -> Grid:
    """Grid restricted to the buses ``keep`` (sorted indices) with new edges (old indices).

    ``edges`` run ``i -> j`` unless ``flipped``; ``rating`` in MVA (NaN for none).
    """
    new_index = np.full(grid.n_buses, -1, dtype=np.int64)
    new_index[keep] = np.arange(len(keep))
    e = new_index[np.where(flipped[:, None], edges[:, ::-1], edges)]
    ok = (e >= 0).all(axis=1)
    e, b, rating, flipped = aggregate_branches(e[ok, 0], e[ok, 1], b[ok], rating[ok])
    return grid.replace(
        bus_numbers=grid.bus_numbers[keep],
        edges=e,
        susceptance=b,
        rating_mva=rating,
        reversed_edges=flipped,
        power=meta.pop("power", grid.power[keep]),
        is_generator=grid.is_generator[keep],
        gen_rating_mva=grid.gen_rating_mva[keep],
        is_inverter=grid.is_inverter[keep],
        is_renewable=grid.is_renewable[keep],
        load_mw=grid.load_mw[keep],
        coordinates=None if grid.coordinates is None else grid.coordinates[keep],
        metadata=meta,
    )


def check_islands(grid: Grid) -> Grid:
    """Keep the largest synchronous island; record the buses dropped (islands, isolated)."""
    from gridnoise.network import connected_components

    _, labels = connected_components(grid.n_buses, grid.edges)
    sizes = np.bincount(labels)
    if len(sizes) == 1:
        return grid
    main = np.argmax(sizes)
    keep = np.flatnonzero(labels == main)
    dropped = grid.bus_numbers[labels != main]
    log.info("%s: dropping %d buses outside the main island", grid.name, len(dropped))
    return _subset(
        grid,
        keep,
        grid.edges,
        grid.susceptance,
        grid.rating_mva,
        grid.reversed_edges,
        dropped_island_buses=[int(x) for x in dropped],
    )


def balance(grid: Grid) -> Grid:
    """Balance injections: spread ``-sum(P)`` over generators in proportion to their rating.

    Cases ship dispatches that do not balance (MATPOWER's slack takes the mismatch, losses
    are not in the DC model). A MATPOWER file keeps every generator's ``PG``, the slack's
    included, so only its true mismatch is spread; pandapower's shipped cases keep no
    set-point for the slack machine, whose share is then part of the mismatch. Rule: the
    synchronous generators' buses take ``-mismatch · S_g / Σ S`` with ``S_g`` their rating
    (``gen_rating_mva``); a grid without generators spreads it evenly over all buses.
    """
    mismatch = float(grid.power.sum())
    out = np.where(grid.is_generator, grid.gen_rating_mva, 0.0)
    share = out / out.sum() if out.sum() > 0 else np.full(grid.n_buses, 1 / grid.n_buses)
    power = grid.power - mismatch * share
    power -= power.mean() if abs(power.sum()) > 1e-12 else 0.0
    frac = abs(mismatch) / max(grid.metadata.get("total_load_pu", 0.0), 1e-300)
    return grid.replace(
        power=power,
        metadata=dict(
            balancing="mismatch spread over synchronous generators in proportion to their rating",
            balanced_mismatch_pu=mismatch,
            balanced_mismatch_fraction_of_load=frac,
        ),
    )


def merge_buses(grid: Grid, branches: dict, threshold: float) -> tuple[Grid, dict]:
    """Merge buses joined by branches with ``|x| < threshold`` (pu) into one bus.

    The merged bus keeps the bus number and coordinates of its first bus (case order);
    injections, ratings and loads add up; flags combine by OR. Branch ratings are summed
    over the branches that become parallel (:func:`aggregate_branches`).
    """
    f, t, x = branches["f"], branches["t"], branches["x"]
    small = np.abs(x) < threshold
    if not small.any():
        return grid, branches
    from scipy.sparse.csgraph import connected_components

    n = grid.n_buses
    a = sp.coo_matrix((np.ones(small.sum()), (f[small], t[small])), shape=(n, n))
    _, labels = connected_components(a, directed=False)
    first = np.full(labels.max() + 1, n, dtype=np.int64)
    np.minimum.at(first, labels, np.arange(n))
    order = np.argsort(first)  # groups in case order of their first bus
    group_of = np.empty_like(order)
    group_of[order] = np.arange(len(order))
    g = group_of[labels]
    reps = first[order]
    k = len(reps)

    def add(v):
        return np.bincount(g, weights=v, minlength=k)

    nf, nt, nx = g[f[~small]], g[t[~small]], x[~small]
    nb = branches["b"][~small]
    rate = branches.get("rate", np.full(len(x), np.nan))[~small]
    edges, b, rating, flipped = aggregate_branches(nf, nt, nb, rate)
    merged = {
        int(grid.bus_numbers[r]): [int(v) for v in grid.bus_numbers[labels == labels[r]]]
        for r in reps
        if (labels == labels[r]).sum() > 1
    }
    out = grid.replace(
        bus_numbers=grid.bus_numbers[reps],
        edges=edges,
        susceptance=b,
        power=add(grid.power),
        rating_mva=rating,
        reversed_edges=flipped,
        is_generator=add(grid.is_generator.astype(float)) > 0,
        gen_rating_mva=add(grid.gen_rating_mva),
        is_inverter=(add(grid.is_inverter.astype(float)) > 0)
        & ~(add(grid.is_generator.astype(float)) > 0),
        is_renewable=add(grid.is_renewable.astype(float)) > 0,
        load_mw=add(grid.load_mw),
        coordinates=None if grid.coordinates is None else grid.coordinates[reps],
        metadata=dict(
            merge_below=threshold,
            merged_branches=int(small.sum()),
            merged_buses=merged,
            slack_index=int(group_of[labels[grid.metadata.get("slack_index", 0)]]),
        ),
    )
    nbr = dict(branches, f=nf, t=nt, x=nx, b=nb, rate=rate)
    return out, nbr


def kron_reduce_grid(grid: Grid, eliminate: np.ndarray, reason: str) -> Grid:
    """Kron-reduce (Schur complement of the susceptance Laplacian) the buses ``eliminate``.

    Injections at eliminated buses are redistributed exactly as in the DC model,
    ``P_k ← P_k − L_ke L_ee⁻¹ P_e`` (zero where the eliminated buses carry no injection).
    A branch the reduction creates, or whose susceptance it changes, is an equivalent of
    several paths, not a line: its rating is NaN (``metadata['kron_unrated_branches']``
    counts the rated branches so lost); the others keep rating and orientation. The
    surviving buses keep their flags (``is_renewable`` included);
    ``metadata['kron_eliminated_renewable_buses']`` lists the renewable buses eliminated.
    """
    from gridnoise.network import edge_list, kron_reduce

    eliminate = np.unique(np.asarray(eliminate, dtype=np.int64))
    if len(eliminate) == 0:
        return grid
    keep = np.setdiff1d(np.arange(grid.n_buses), eliminate)
    lap = grid.susceptance_laplacian()
    reduced = kron_reduce(lap, keep)
    power = grid.power[keep].copy()
    p_e = grid.power[eliminate]
    if np.abs(p_e).max() > 0:
        lap = lap.tocsr()
        l_ee = lap[eliminate][:, eliminate].tocsc()
        l_ke = lap[keep][:, eliminate]
        power -= l_ke @ spla.spsolve(l_ee, p_e)
    edges, b = edge_list(reduced)
    back = keep[edges]
    rating, flipped = _surviving_branches(grid, back, b)
    meta = dict(grid.metadata)
    steps = list(meta.get("kron_reductions", []))
    steps.append(
        dict(reason=reason, eliminated_buses=[int(v) for v in grid.bus_numbers[eliminate]])
    )
    lost = int(np.isfinite(grid.rating_mva).sum() - np.isfinite(rating).sum())
    renewable = [int(v) for v in grid.bus_numbers[eliminate[grid.is_renewable[eliminate]]]]
    extra = {}
    if renewable:  # a zero-injection renewable bus: its feed-in cannot be a source here
        log.info("%s: Kron reduction eliminates %d renewable buses", grid.name, len(renewable))
        extra["kron_eliminated_renewable_buses"] = [
            *meta.get("kron_eliminated_renewable_buses", []),
            *renewable,
        ]
    return _subset(
        grid,
        keep,
        back,
        b,
        rating,
        flipped,
        power=power,
        kron_reductions=steps,
        kron_unrated_branches=int(meta.get("kron_unrated_branches", 0)) + lost,
        **extra,
    )


def _surviving_branches(grid: Grid, edges: np.ndarray, b: np.ndarray):
    """Rating and orientation of reduced branches (old indices, ``i < j``) that are the
    grid's own, unchanged (susceptance within 1e-9); NaN rating and ``i -> j`` elsewhere."""
    n = grid.n_buses
    old = {int(k): e for e, k in enumerate(grid.edges[:, 0] * n + grid.edges[:, 1])}
    rating = np.full(len(edges), np.nan)
    flipped = np.zeros(len(edges), dtype=bool)
    for e, key in enumerate(edges[:, 0] * n + edges[:, 1]):
        k = old.get(int(key))
        if k is None:
            continue
        flipped[e] = grid.reversed_edges[k]
        if abs(b[e] - grid.susceptance[k]) <= 1e-9 * abs(grid.susceptance[k]):
            rating[e] = grid.rating_mva[k]
    return rating, flipped


def _negative_end_buses(grid: Grid, branches: dict) -> np.ndarray:
    """Indices (in ``grid``) of zero-injection buses at ends of negative-reactance branches."""
    neg = branches["x"] < 0
    numbers = np.unique(np.concatenate([branches["f_bus"][neg], branches["t_bus"][neg]]))
    present = np.isin(numbers, grid.bus_numbers)
    ends = grid.index_of(numbers[present]) if present.any() else np.zeros(0, np.int64)
    zero = (np.abs(grid.power[ends]) < _ZERO) & ~grid.is_generator[ends]
    return ends[zero]


def check_definite(grid: Grid) -> None:
    """Raise unless the susceptance Laplacian is positive semi-definite."""
    from gridnoise.network import count_negative_eigenvalues

    n_neg = count_negative_eigenvalues(grid.susceptance_laplacian())
    if n_neg:
        raise GridError(
            f"grid {grid.name!r}: the susceptance Laplacian has {n_neg} negative eigenvalue(s) "
            "(negative-reactance branches); try kron: zero_injection or generators"
        )


def prepare(grid: Grid, branches: dict, prep: Preparation = Preparation()) -> Grid:
    """Prepare a raw grid: merge → islands → balance → Kron reduction → definiteness check.

    Parameters
    ----------
    grid : Grid
        Raw grid from a reader (unbalanced, unreduced).
    branches : dict
        The reader's per-branch data (``f``, ``t`` indices into ``grid``, ``x``, ``b``).
    prep : Preparation
        Options.
    """
    if prep.merge_below is not None:
        grid, branches = merge_buses(grid, branches, prep.merge_below)
        if grid.n_buses < 2:
            raise GridError(
                f"grid {grid.name!r}: merge_below: merging the branches with |x| < "
                f"{prep.merge_below:g} pu leaves {grid.n_buses} bus; lower it"
            )
    by_number = dict(
        f_bus=grid.bus_numbers[branches["f"]],
        t_bus=grid.bus_numbers[branches["t"]],
        x=branches["x"],
    )
    grid = balance(check_islands(grid))
    if prep.kron is KronMode.NEGATIVE:
        grid = kron_reduce_grid(
            grid,
            _negative_end_buses(grid, by_number),
            "zero-injection ends of negative-reactance branches",
        )
    elif prep.kron is KronMode.ZERO_INJECTION:
        zero = np.flatnonzero((np.abs(grid.power) < _ZERO) & ~grid.is_generator)
        grid = kron_reduce_grid(grid, zero, "all zero-injection buses")
    elif prep.kron is KronMode.GENERATORS:
        grid = kron_reduce_grid(grid, np.flatnonzero(~grid.is_generator), "onto generator buses")
    grid = check_islands(grid)
    check_definite(grid)
    return grid.replace(metadata=dict(kron_mode=prep.kron.value))
