"""Read cases through pandapower into a raw :class:`Grid` (MATPOWER's DC model data)."""

from __future__ import annotations

import json
import logging
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._model import Grid, GridError

__all__ = [
    "net_from_case",
    "net_from_matpower_file",
    "net_from_json",
    "grid_from_net",
    "aggregate_edges",
    "aggregate_branches",
    "branch_ratings",
    "FileDispatch",
]

log = logging.getLogger(__name__)

# MATPOWER column indices (0-based) of bus, branch and gen tables.
_BUS_I, _PD, _GS = 0, 2, 4
_F_BUS, _T_BUS, _BR_X, _RATE_A, _TAP, _SHIFT, _BR_STATUS = 0, 1, 3, 5, 8, 9, 10
#: pandapower's stand-in for a MATPOWER ``RATE_A = 0`` (unlimited): ``max_i_ka`` (kA) of a
#: line, ``sn_mva`` of a transformer (``pandapower.converter.pypower.from_ppc.MAX_VAL``).
_PANDAPOWER_UNLIMITED = 99999.0
#: Branch tables whose RATE_A pandapower writes as 100 MVA without ``max_loading_percent``.
_PLACEHOLDER_TABLES = ("line", "trafo", "trafo3w")
_GEN_BUS, _PG, _GEN_STATUS, _PMAX = 0, 1, 7, 8


def net_from_case(loader: str):
    """Load a pandapower case shipped with pandapower (offline).

    Parameters
    ----------
    loader : str
        Name of the function in ``pandapower.networks``.
    """
    import pandapower.networks as pn

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        logging.getLogger("pandapower").setLevel(logging.ERROR)
        return getattr(pn, loader)()


def _first_line(exc: BaseException) -> str:
    """The first line of an exception's message (a reader's can run over several)."""
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else ""


def net_from_json(path: Path):
    """Read a pandapower net saved with ``pandapower.to_json``.

    Raises
    ------
    GridError
        Naming the file when it is missing or not a pandapower JSON net.
    """
    import pandapower as pp

    path = Path(path)
    if not path.is_file():
        raise GridError(f"pandapower net {str(path)!r} does not exist")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            logging.getLogger("pandapower").setLevel(logging.ERROR)
            net = pp.from_json(str(path))
    except Exception as exc:  # any reader failure is a user's data problem here
        raise GridError(
            f"pandapower net {str(path)!r} is not a readable pandapower JSON net "
            f"({type(exc).__name__}: {_first_line(exc)})"
        ) from None
    if not hasattr(net, "bus") or not len(net.bus):
        raise GridError(f"pandapower net {str(path)!r} has no buses")
    return net


@dataclass(frozen=True)
class FileDispatch:
    """Active-power balance of a MATPOWER file, per bus in the file's bus order (MW).

    Read from the file's own ``gen`` and ``bus`` tables, because pandapower's converter turns
    the slack generator into an external grid without a set-point (its ``PG`` is lost) and
    generators at PQ buses into static generators folded into the load.

    Attributes
    ----------
    generation_mw : ndarray, shape (N,)
        Summed ``PG`` of the in-service generators (``GEN_STATUS > 0``) at each bus, the
        slack's included (MW).
    demand_mw : ndarray, shape (N,)
        ``PD + GS`` at each bus: load plus shunt conductance at 1 pu voltage (MW).
    n_generators : int
        In-service generators in the file.
    branch_ends : ndarray of int, shape (B, 2), optional
        ``(F_BUS, T_BUS)`` of the in-service branches as positions in the bus order, in the
        file's order and orientation (pandapower turns transformers high -> low voltage).
    branch_rate_a : ndarray, shape (B,), optional
        Their ``RATE_A`` (MVA), NaN for ``RATE_A = 0`` (MATPOWER's "unlimited").
    renewable : ndarray of bool, shape (N,), optional
        Buses with an in-service generator whose ``mpc.genfuel`` entry is a variable
        renewable (:data:`RENEWABLE_FUELS`); None when the file has no ``mpc.genfuel``.
    """

    generation_mw: np.ndarray
    demand_mw: np.ndarray
    n_generators: int
    branch_ends: np.ndarray | None = None
    branch_rate_a: np.ndarray | None = None
    renewable: np.ndarray | None = None


#: ``mpc.genfuel`` entries (or their words, e.g. ``wind_offshore``) that mark a generator as
#: variable, inverter-connected renewable feed-in (MATPOWER's ``genfuels``: ``wind``,
#: ``solar``; ``pv``, ``wave``, ``tidal`` as other cases spell them).
RENEWABLE_FUELS = frozenset({"wind", "solar", "pv", "photovoltaic", "wave", "tidal"})


def _genfuel(path: Path, n_gen: int) -> list[str] | None:
    """The ``mpc.genfuel`` cell array of a file (one fuel per ``mpc.gen`` row), or None."""
    text = re.sub(r"%[^\n]*", "", path.read_text(errors="replace"))  # MATLAB comments
    match = re.search(r"mpc\.genfuel\s*=\s*\{(?P<cells>.*?)\}\s*;", text, re.DOTALL)
    if match is None:
        return None
    fuels = re.findall(r"'([^']*)'|\"([^\"]*)\"", match.group("cells"))
    fuels = [(a or b).strip().lower() for a, b in fuels]
    if len(fuels) != n_gen:
        raise GridError(
            f"case file {str(path)!r}: mpc.genfuel has {len(fuels)} entries, mpc.gen "
            f"{n_gen} rows (one fuel per generator)"
        )
    return fuels


def _is_renewable_fuel(fuel: str) -> bool:
    return any(word in RENEWABLE_FUELS for word in re.split(r"[^a-z0-9]+", fuel))


def _file_dispatch(frames, path: Path) -> FileDispatch:
    bus_i = np.asarray(frames.bus.index, dtype=np.int64)
    position = {int(b): k for k, b in enumerate(bus_i)}
    gen = frames.gen
    on = np.asarray(gen["GEN_STATUS"], dtype=float) > 0
    g_bus = np.asarray(gen["GEN_BUS"], dtype=np.int64)[on]
    unknown = sorted({int(b) for b in g_bus} - set(position))
    if unknown:
        raise GridError(
            f"case file {str(path)!r}: mpc.gen names bus {unknown[0]}, which mpc.bus does not list"
        )
    pos = np.array([position[int(b)] for b in g_bus], dtype=np.int64)
    pg = np.bincount(pos, weights=np.asarray(gen["PG"], dtype=float)[on], minlength=len(bus_i))
    demand = np.asarray(frames.bus["PD"], dtype=float) + np.asarray(frames.bus["GS"], dtype=float)
    br = frames.branch
    live = np.asarray(br["BR_STATUS"], dtype=float) > 0
    ends = np.array(
        [[position.get(int(b), -1) for b in np.asarray(br[c])[live]] for c in ("F_BUS", "T_BUS")],
        dtype=np.int64,
    ).T.reshape(-1, 2)
    rate = np.asarray(br["RATE_A"], dtype=float)[live] if "RATE_A" in br else np.zeros(len(ends))
    rate = np.where(np.isfinite(rate) & (rate > 0), rate, np.nan)
    fuels = _genfuel(path, len(gen))
    renewable = None
    if fuels is not None:
        marked = np.array([_is_renewable_fuel(f) for f in fuels], dtype=bool)[on]
        renewable = np.bincount(pos[marked], minlength=len(bus_i)) > 0
    return FileDispatch(
        generation_mw=pg,
        demand_mw=demand,
        n_generators=int(on.sum()),
        branch_ends=ends,
        branch_rate_a=rate,
        renewable=renewable,
    )


def net_from_matpower_file(path: Path):
    """Read a user's MATPOWER ``.m`` case file with pandapower's converter.

    pandapower reads the file with ``matpowercaseframes``; the dispatch comes from the file's
    own tables (see :class:`FileDispatch`).

    Returns
    -------
    net : pandapowerNet
        The converted case; ``bus.name`` holds the file's ``BUS_I``.
    dispatch : FileDispatch
        Every in-service generator's ``PG`` and every bus's demand, as the file gives them.

    Raises
    ------
    GridError
        Naming the file and the problem when it is missing or cannot be parsed.
    """
    path = Path(path)
    if path.is_dir():
        raise GridError(f"case file {str(path)!r} is a directory, not a MATPOWER .m file")
    if not path.is_file():
        raise GridError(f"case file {str(path)!r} does not exist")
    if path.suffix.lower() != ".m":
        raise GridError(f"case file {str(path)!r}: expected a MATPOWER .m file")
    from matpowercaseframes import CaseFrames
    from pandapower.converter.matpower.from_mpc import from_mpc

    empty = _empty_tables(path)
    if empty:
        raise GridError(
            f"case file {str(path)!r}: mpc.{empty[0]} is empty (a grid needs buses, "
            "branches and at least one generator)"
        )
    try:
        frames = CaseFrames(str(path))
    except Exception:  # the reader fails in many ways on non-MATPOWER text
        raise GridError(
            f"case file {str(path)!r} is not a readable MATPOWER case "
            "(expected 'function mpc = ...' with mpc.bus, mpc.gen, mpc.branch)"
        ) from None
    missing = [k for k in ("bus", "gen", "branch") if getattr(frames, k, None) is None]
    if missing:
        raise GridError(f"case file {str(path)!r} lacks mpc.{', mpc.'.join(missing)}")
    _check_file_tables(path, frames)
    _check_file_islands(path, frames)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            logging.getLogger("pandapower").setLevel(logging.ERROR)
            net = from_mpc(str(path))
    except Exception as exc:  # any parser failure is a user's data problem here
        raise GridError(
            f"case file {str(path)!r} is not a readable MATPOWER case: {type(exc).__name__}: {exc}"
        ) from None
    if len(net.bus) != len(frames.bus):
        raise GridError(
            f"case file {str(path)!r}: pandapower read {len(net.bus)} of {len(frames.bus)} buses"
        )
    net.bus["name"] = np.asarray(frames.bus.index, dtype=np.int64)  # the file's own bus_i
    return net, _file_dispatch(frames, path)


def _empty_tables(path: Path) -> list[str]:
    """The tables among ``mpc.bus``, ``mpc.gen``, ``mpc.branch`` written as ``[ ]``."""
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return []
    return [k for k in ("bus", "gen", "branch") if re.search(rf"mpc\.{k}\s*=\s*\[\s*\]", text)]


def _check_file_tables(path: Path, frames) -> None:
    """Refuse what pandapower's converter fails on, or reads as something else: a base
    power that is not a positive number, bus numbers that are not positive integers
    (``20.5`` was read as bus 20), no generator in service, no in-service generator at a
    reference bus (``BUS_TYPE`` 3)."""
    where = f"case file {str(path)!r}"
    try:
        base = float(frames.baseMVA)
    except (TypeError, ValueError, AttributeError):
        base = float("nan")
    if not (np.isfinite(base) and base > 0):
        raise GridError(
            f"{where}: mpc.baseMVA = {getattr(frames, 'baseMVA', None)!r}; the base power "
            "must be a positive number of MVA, e.g. 100"
        )
    numbers = {
        ("bus", "BUS_I"): np.asarray(  # the column: the index is cast to integers
            frames.bus["BUS_I"] if "BUS_I" in frames.bus else frames.bus.index, dtype=float
        ),
        ("gen", "GEN_BUS"): np.asarray(frames.gen["GEN_BUS"], dtype=float),
        ("branch", "F_BUS"): np.asarray(frames.branch["F_BUS"], dtype=float),
        ("branch", "T_BUS"): np.asarray(frames.branch["T_BUS"], dtype=float),
    }
    for (table, column), values in numbers.items():
        bad = values[~(np.isfinite(values) & (values >= 1) & (values == np.round(values)))]
        if bad.size:
            raise GridError(
                f"{where}: {column} = {bad[0]:g} in mpc.{table} is not a bus number "
                "(a positive integer)"
            )
    on = np.asarray(frames.gen["GEN_STATUS"], dtype=float) > 0
    if not on.any():
        raise GridError(
            f"{where}: no generator is in service (GEN_STATUS > 0 in mpc.gen); a grid needs one"
        )
    bus_type = np.asarray(frames.bus["BUS_TYPE"], dtype=float)
    reference = set(numbers["bus", "BUS_I"][bus_type == 3])
    if not reference & set(numbers["gen", "GEN_BUS"][on]):
        raise GridError(
            f"{where}: no in-service generator at a reference bus (BUS_TYPE 3 in mpc.bus): "
            "give one generator's bus type 3"
        )


def _check_file_islands(path: Path, frames) -> None:
    """Refuse a case file whose in-service branches leave buses in more than one island.

    pandapower drops isolated buses and unsupplied islands from its internal model, so
    this is checked on the file's own tables (``check_islands`` keeps the main island of
    a grid after preparation; a user's file is refused instead of silently shrunk).
    """
    from gridnoise.network import connected_components

    numbers = np.asarray(frames.bus.index, dtype=np.int64)
    br = frames.branch
    live = np.asarray(br["BR_STATUS"], dtype=float) > 0
    pos = {int(b): i for i, b in enumerate(numbers)}
    try:
        ends = [[pos[int(b)] for b in np.asarray(br[c])[live]] for c in ("F_BUS", "T_BUS")]
    except KeyError as exc:
        raise GridError(
            f"case file {str(path)!r}: a branch names bus {exc.args[0]}, which is not in mpc.bus"
        ) from None
    edges = np.stack([np.asarray(e, dtype=np.int64) for e in ends], axis=1).reshape(-1, 2)
    _, labels = connected_components(len(numbers), edges)
    sizes = np.bincount(labels)
    if len(sizes) > 1:
        small = np.argsort(-sizes, kind="stable")[1:]
        parts = [numbers[labels == c] for c in small[:3]]
        listed = "; ".join(
            ", ".join(str(b) for b in part[:8]) + (" ..." if len(part) > 8 else "")
            for part in parts
        ) + ("; ..." if len(small) > 3 else "")
        raise GridError(
            f"case file {str(path)!r}: the in-service branches form {len(sizes)} islands; the "
            f"main one has {sizes.max()} buses, not connected to it: {listed} (connect them or "
            "remove them from the file)"
        )


def aggregate_edges(f: np.ndarray, t: np.ndarray, b: np.ndarray):
    """Sum parallel branches: returns ``edges (E, 2)`` with ``i < j`` and summed ``b``.

    Self-loops (``f == t``) are dropped.
    """
    edges, summed, _, _ = aggregate_branches(f, t, b)
    return edges, summed


def aggregate_branches(f: np.ndarray, t: np.ndarray, b: np.ndarray, rating=None):
    """:func:`aggregate_edges` with ratings and orientations carried along.

    Parameters
    ----------
    f, t : ndarray of int
        From and to bus indices of each branch, as the case orients them.
    b : ndarray
        Susceptances (pu).
    rating : ndarray, optional
        Ratings (MVA, NaN for none); default all NaN.

    Returns
    -------
    edges : ndarray (E, 2)
        ``i < j``.
    b : ndarray (E,)
        Summed susceptances (pu).
    rating : ndarray (E,)
        Summed ratings of the parallel branches (MVA); NaN if any of them has none.
    reversed : ndarray of bool (E,)
        Whether the first branch of the pair (in input order) runs from ``j`` to ``i``.
    """
    f, t, b = np.asarray(f), np.asarray(t), np.asarray(b, dtype=float)
    rating = np.full(len(b), np.nan) if rating is None else np.asarray(rating, dtype=float)
    keep = f != t
    lo, hi, b = np.minimum(f, t)[keep], np.maximum(f, t)[keep], b[keep]
    flipped, rating = (f > t)[keep], rating[keep]
    if len(lo) == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0), np.zeros(0), np.zeros(0, bool)
    pairs, first, inverse = np.unique(
        np.stack([lo, hi], axis=1), axis=0, return_index=True, return_inverse=True
    )
    inverse = inverse.ravel()
    summed = np.bincount(inverse, weights=b, minlength=len(pairs))
    rated = np.bincount(inverse, weights=rating, minlength=len(pairs))  # NaN propagates
    return pairs.astype(np.int64), summed, rated, flipped[first]


def branch_ratings(net, branch: np.ndarray) -> np.ndarray:
    """MATPOWER ``RATE_A`` (MVA) of every row of pandapower's ``ppc['branch']``; NaN for none.

    pandapower writes ``RATE_A = max_loading_percent/100 * sqrt(3) vn_kv max_i_ka df
    parallel`` for a line and ``max_loading_percent/100 * sn_mva`` for a transformer; its
    MATPOWER reader stores a case's ``RATE_A`` as exactly that (``max_loading_percent =
    100``, ``max_i_ka = RATE_A / (sqrt(3) vn_kv)``, transformer ``sn_mva = RATE_A``), so the
    round trip returns the case's own ``RATE_A`` (rounded to 1e-6 MVA to drop the round
    trip's float noise). NaN where the case has none: ``RATE_A = 0``
    (MATPOWER's "unlimited", which pandapower stores as ``max_i_ka`` or ``sn_mva`` =
    99999), a table without ``max_loading_percent`` (pandapower then writes a placeholder
    100 MVA), a non-positive or non-finite value.
    """
    rate = np.asarray(branch[:, _RATE_A], dtype=float).copy()
    # RATE_A = 0 comes back as sqrt(3) vn_kv * 99999 kA (a line) or 99999 MVA (a
    # transformer): no real branch is rated 1e5 MVA
    rate[rate >= _PANDAPOWER_UNLIMITED * (1.0 - 1e-9)] = np.nan
    placeholder = _placeholder_rows(net, len(rate))
    rate[placeholder] = np.nan
    rate[~(np.isfinite(rate) & (rate > 0))] = np.nan
    return np.round(rate, 6)  # the round trip through sqrt(3) vn_kv leaves ~1e-13 MVA


def _bus_numbers(net) -> np.ndarray:
    names = net.bus["name"]
    try:
        numbers = np.asarray([int(x) for x in names], dtype=np.int64)
        if len(np.unique(numbers)) == len(numbers):
            return numbers
    except (TypeError, ValueError):
        pass
    return np.asarray(net.bus.index, dtype=np.int64)


def _coordinates(net) -> np.ndarray | None:
    if "geo" not in net.bus:
        return None
    out = np.full((len(net.bus), 2), np.nan)
    for k, g in enumerate(net.bus["geo"].values):
        try:
            out[k] = json.loads(g)["coordinates"][:2]
        except (TypeError, ValueError, KeyError, IndexError):
            return None
    return out


def _ratings(net, lookup, pos_of_ppc, n: int) -> np.ndarray:
    """Summed rating (MVA) of the synchronous machines (``gen`` and ``ext_grid``) per bus.

    ``max_p_mw`` where positive and finite, else ``sn_mva``, else ``|p_mw|``.
    """
    out = np.zeros(n)
    for table in (net.ext_grid, net.gen):
        if not len(table):
            continue
        t = table[table.in_service.astype(bool)]
        r = np.zeros(len(t))
        for col in ("p_mw", "sn_mva", "max_p_mw"):  # later columns take precedence
            if col in t:
                v = np.abs(t[col].to_numpy(dtype=float))
                r = np.where(np.isfinite(v) & (v > 0), v, r)
        np.add.at(out, pos_of_ppc[lookup[t.bus.values]], r)
    return out


def _placeholder_rows(net, n_rows: int) -> np.ndarray:
    """Rows of ``ppc['branch']`` whose ``RATE_A`` is pandapower's placeholder (100 MVA for a
    line or transformer table without ``max_loading_percent``; an ``impedance`` writes its
    ``sn_mva``).

    ``ppc['branch']`` holds the in-service elements of the branch tables in the order of
    ``net._pd2ppc_lookups['branch']``; if that cannot be matched, every row of a grid with
    such a table counts as a placeholder.
    """
    tables = net._pd2ppc_lookups.get("branch", {})
    flags = []
    for table in sorted(tables, key=lambda k: tables[k][0]):
        frame = net[table]
        on = (
            frame["in_service"].to_numpy(dtype=bool)
            if "in_service" in frame
            else np.ones(len(frame), bool)
        )
        placeholder = table in _PLACEHOLDER_TABLES and "max_loading_percent" not in frame
        flags.append(np.full(int(on.sum()), placeholder))
    flag = np.concatenate(flags) if flags else np.zeros(0, bool)
    if len(flag) == n_rows:
        return flag
    return np.full(n_rows, bool(flag.any()))


def _file_orientation(edges, rating, flipped, dispatch: FileDispatch, f, t, rate):
    """Ratings and orientations from the file's own branch table where it matches ``edges``.

    Returns the merged branches' ``rating``, ``flipped`` and, per (pandapower) branch,
    ``f``, ``t`` turned to the file's orientation of their pair and ``rate`` with each
    pair's summed rating split evenly over its branches (so that sums over branches that
    a bus merge makes parallel stay exact; NaN stays NaN).
    """
    ends = dispatch.branch_ends
    pairs, _, file_rating, turned = aggregate_branches(
        ends[:, 0], ends[:, 1], np.ones(len(ends)), dispatch.branch_rate_a
    )
    if not np.array_equal(pairs, edges):
        log.warning(
            "the file's branch table does not match pandapower's branches; ratings "
            "and orientations as pandapower converted them"
        )
        return rating, flipped, f, t, rate
    if np.any(f == t):  # self-loops are not in ``pairs``: keep pandapower's per-branch data
        return file_rating, turned, f, t, rate
    lo, hi = np.minimum(f, t), np.maximum(f, t)
    row = np.searchsorted(pairs[:, 0] * (hi.max() + 1) + pairs[:, 1], lo * (hi.max() + 1) + hi)
    count = np.bincount(row, minlength=len(pairs))
    f, t = np.where(turned[row], hi, lo), np.where(turned[row], lo, hi)
    return file_rating, turned, f, t, file_rating[row] / count[row]


def grid_from_net(
    net, name: str, metadata: dict, dispatch: FileDispatch | None = None
) -> tuple[Grid, dict]:
    """The raw grid of a pandapower net: MATPOWER's DC model (``makeBdc``) data.

    Branch susceptance ``b = 1/(x·tap)`` (tap 0 means 1), parallel branches summed,
    out-of-service branches dropped; injections ``P = (PG − PD − GS)/baseMVA − Pbusinj`` with
    phase shifters as equivalent injections ``Pbusinj = Cftᵀ(−b·shift)`` exactly as MATPOWER's
    DC model does. Not yet balanced: ``metadata['mismatch_pu']`` records ``sum(P)``.
    Renewable buses (``is_renewable``): every in-service ``sgen``, or where ``dispatch``
    carries a file's ``mpc.genfuel``, the generators it marks renewable.

    ``PG − PD − GS`` comes from ``dispatch`` where given (a MATPOWER file: every generator's
    ``PG``, the slack's included), else from pandapower's model of the net, where the slack
    (``ext_grid``) has no set-point and so contributes nothing: its share of the generation
    then comes from the balancing (:func:`gridnoise.grids.balance`).

    Returns
    -------
    grid : Grid
        The raw grid (unbalanced, unreduced).
    branches : dict
        Per-branch data before aggregation: ``f``, ``t`` (bus indices, as the case orients
        them), ``x`` (pu), ``b`` (pu), ``rate`` (``RATE_A``, MVA, NaN for none:
        :func:`branch_ratings`).
    """
    from pandapower.converter.pypower.to_ppc import to_ppc

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ppc = to_ppc(net, init="flat", calculate_voltage_angles=True)
    except UserWarning as exc:  # pandapower raises it, e.g. "No reference bus is available"
        raise GridError(f"grid {name!r}: pandapower cannot model it: {exc}") from None
    bus, branch, gen = (np.real(ppc[k]) for k in ("bus", "branch", "gen"))
    base = float(ppc["baseMVA"])
    lookup = net._pd2ppc_lookups["bus"]
    ppc_of_bus = lookup[net.bus.index.values]
    if not np.array_equal(np.sort(ppc_of_bus), np.arange(len(net.bus))) or len(bus) != len(net.bus):
        raise GridError(
            f"grid {name!r}: pandapower's internal model does not map one-to-one "
            "onto the case's buses (auxiliary buses); not supported"
        )
    pos_of_ppc = np.empty(len(ppc_of_bus), dtype=np.int64)
    pos_of_ppc[ppc_of_bus] = np.arange(len(ppc_of_bus))
    n = len(bus)

    live = branch[:, _BR_STATUS] > 0
    br = branch[live]
    rate = branch_ratings(net, branch)[live]
    x = br[:, _BR_X]
    if not np.all(np.isfinite(x)):
        raise GridError(
            f"grid {name!r}: {(~np.isfinite(x)).sum()} in-service branches have a "
            "non-finite reactance (NaN or inf)"
        )
    if np.any(x == 0):
        raise GridError(f"grid {name!r}: {(x == 0).sum()} in-service branches have zero reactance")
    tap = np.where(br[:, _TAP] == 0, 1.0, br[:, _TAP])
    b = 1.0 / (x * tap)
    f = pos_of_ppc[br[:, _F_BUS].astype(np.int64)]
    t = pos_of_ppc[br[:, _T_BUS].astype(np.int64)]
    shift = np.deg2rad(br[:, _SHIFT])
    pfinj = -b * shift
    pbusinj = np.bincount(f, weights=pfinj, minlength=n) - np.bincount(
        t, weights=pfinj, minlength=n
    )

    g_on = gen[gen[:, _GEN_STATUS] > 0]
    g_bus = pos_of_ppc[g_on[:, _GEN_BUS].astype(np.int64)]
    pg = np.bincount(g_bus, weights=g_on[:, _PG], minlength=n)
    bus_pos = pos_of_ppc[bus[:, _BUS_I].astype(np.int64)]
    pd = np.zeros(n)
    gs = np.zeros(n)
    pd[bus_pos] = bus[:, _PD]
    gs[bus_pos] = bus[:, _GS]
    if dispatch is not None:  # net.bus is in the file's bus order
        pg, pd, gs = dispatch.generation_mw, dispatch.demand_mw, np.zeros(n)
    power = (pg - pd - gs) / base - pbusinj

    gen_rating = _ratings(net, lookup, pos_of_ppc, n)
    is_gen = np.bincount(g_bus, minlength=n) > 0
    is_inv = np.zeros(n, dtype=bool)
    if len(net.sgen):
        sg = net.sgen[net.sgen.in_service.astype(bool)]
        is_inv[pos_of_ppc[lookup[sg.bus.values]]] = True
    is_renewable = is_inv.copy()  # every in-service sgen, also beside a synchronous machine
    is_inv &= ~is_gen
    if dispatch is not None and dispatch.renewable is not None:
        is_renewable = dispatch.renewable  # the file's fuel column decides (bus order)
    load = np.zeros(n)
    if len(net.load):
        ld = net.load[net.load.in_service.astype(bool)]
        np.add.at(load, pos_of_ppc[lookup[ld.bus.values]], ld.p_mw.values * ld.scaling.values)

    slack_rows = np.flatnonzero(bus[:, 1] == 3)
    slack = int(pos_of_ppc[int(bus[slack_rows[0], _BUS_I])]) if len(slack_rows) else 0
    isolated = np.flatnonzero(bus[:, 1] == 4)
    edges, bsum, rating, flipped = aggregate_branches(f, t, b, rate)
    if dispatch is not None and dispatch.branch_ends is not None:
        rating, flipped, f, t, rate = _file_orientation(
            edges, rating, flipped, dispatch, f, t, rate
        )
    meta = dict(metadata)
    meta.update(
        slack_index=slack,
        mismatch_pu=float(power.sum()),
        total_load_pu=float(pd.sum() / base),
        generation_mw=float(pg.sum()),
        demand_mw=float((pd + gs).sum()),
        dispatch_source=(
            "the file's gen table: PG of every in-service generator, slack included"
            if dispatch is not None
            else "pandapower's case: the slack (ext_grid) has no set-point, its share "
            "comes from the balancing"
        ),
        n_negative_reactance=int((x < 0).sum()),
        n_phase_shifters=int((shift != 0).sum()),
        isolated_buses=[int(i) for i in pos_of_ppc[isolated.astype(np.int64)]],
        raw_reactance_min_abs=float(np.abs(x).min()) if len(x) else float("nan"),
        n_rated_branches=int(np.isfinite(rate).sum()),
    )
    numbers = _bus_numbers(net)
    coords = _coordinates(net)
    return Grid(
        name=name,
        bus_numbers=numbers,
        edges=edges,
        susceptance=bsum,
        power=power,
        is_generator=is_gen,
        gen_rating_mva=gen_rating,
        is_inverter=is_inv,
        load_mw=load,
        base_mva=base,
        frequency_hz=float(net.f_hz),
        coordinates=coords,
        metadata=meta,
        rating_mva=rating,
        reversed_edges=flipped,
        is_renewable=is_renewable,
    ), dict(f=f, t=t, x=x, b=b, rate=rate)
