"""Read a PyPSA network (netCDF) into a raw :class:`Grid`, through a pandapower net.

``grid: {pypsa: network.nc}``. The network's AC buses, lines and transformers become a
pandapower net of the same impedances, which :func:`grid_from_net` reads exactly as it
reads a MATPOWER case (the DC model); the active-power set-points of the first snapshot
are the dispatch. PyPSA is an optional dependency (``pip install gridnoise[pypsa]``).
"""

from __future__ import annotations

import logging
import math
import warnings
from pathlib import Path

import numpy as np

from ._model import Grid, GridError
from ._pandapower import FileDispatch, _first_line, _is_renewable_fuel, grid_from_net

__all__ = ["grid_from_pypsa", "read_pypsa"]

log = logging.getLogger(__name__)

#: pandapower's ``max_i_ka`` for a branch without a rating (``RATE_A = 0``, unlimited).
_UNRATED_KA = 99999.0


def read_pypsa(path: Path):
    """The PyPSA network of a netCDF file.

    Raises
    ------
    GridError
        Naming the file when it is missing, PyPSA is not installed, or it is not a network.
    """
    path = Path(path)
    if not path.is_file():
        raise GridError(f"PyPSA network {str(path)!r} does not exist")
    try:
        import pypsa
    except ImportError:
        raise GridError(
            f"PyPSA network {str(path)!r}: reading it needs PyPSA (pip install 'gridnoise[pypsa]')"
        ) from None
    logging.getLogger("pypsa").setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return pypsa.Network(str(path))
    except Exception as exc:  # netCDF and PyPSA fail in many ways on other files
        raise GridError(
            f"PyPSA network {str(path)!r} is not a readable PyPSA netCDF network "
            f"({type(exc).__name__}: {_first_line(exc)})"
        ) from None


def _first_snapshot(network, component: str, frame) -> np.ndarray:
    """``p_set`` (MW) of every ``component`` at the network's first snapshot."""
    if not len(frame):
        return np.zeros(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dense = network.get_switchable_as_dense(component, "p_set")
    return dense.iloc[0].reindex(frame.index).to_numpy(dtype=float)


def _rating_ka(s_nom: float, v_kv: float) -> float:
    ok = np.isfinite(s_nom) and s_nom > 0
    return s_nom / (math.sqrt(3.0) * v_kv) if ok else _UNRATED_KA


def _net_of(network, name: str):
    """A pandapower net with the network's buses, branches, machines and loads."""
    import pandapower as pp

    buses = network.buses
    carrier = buses["carrier"].fillna("AC") if "carrier" in buses else None
    if carrier is not None and not carrier.isin(["AC", ""]).all():
        other = buses.index[~carrier.isin(["AC", ""])]
        raise GridError(
            f"grid {name!r}: {len(other)} PyPSA buses are not AC buses (e.g. {other[0]!r}); "
            "remove them and their links"
        )
    net = pp.create_empty_network(name=name, sn_mva=100.0, f_hz=50.0)
    numbers = _bus_numbers(buses.index)
    position = {bus: k for k, bus in enumerate(buses.index)}
    for k, (bus, v) in enumerate(buses["v_nom"].items()):
        if not (np.isfinite(v) and v > 0):
            raise GridError(f"grid {name!r}: bus {bus!r} has v_nom = {v} (kV, must be > 0)")
        pp.create_bus(net, vn_kv=float(v), name=int(numbers[k]), index=k)
    v_nom = buses["v_nom"].to_numpy(dtype=float)
    for line, row in network.lines.iterrows():
        f, t = position[row.bus0], position[row.bus1]
        pp.create_line_from_parameters(
            net, f, t, length_km=1.0, r_ohm_per_km=float(row.r), x_ohm_per_km=float(row.x),
            c_nf_per_km=0.0, max_i_ka=_rating_ka(float(row.s_nom), v_nom[f]),
            max_loading_percent=100.0, name=str(line),
        )  # fmt: skip
    for trafo, row in network.transformers.iterrows():
        if float(row.tap_ratio) != 1.0:
            raise GridError(
                f"grid {name!r}: transformer {trafo!r} has tap_ratio {row.tap_ratio} "
                "(only 1 is read)"
            )
        f, t = position[row.bus0], position[row.bus1]
        s_nom = float(row.s_nom)
        if not (np.isfinite(s_nom) and s_nom > 0):
            raise GridError(f"grid {name!r}: transformer {trafo!r} needs s_nom > 0 (MVA)")
        r, x = float(row.r), float(row.x)  # pu on s_nom
        pp.create_transformer_from_parameters(
            net, f, t, sn_mva=s_nom, vn_hv_kv=v_nom[f], vn_lv_kv=v_nom[t],
            vkr_percent=100.0 * r, vk_percent=100.0 * math.copysign(math.hypot(r, x), x),
            pfe_kw=0.0, i0_percent=0.0, shift_degree=float(row.phase_shift),
            max_loading_percent=100.0, name=str(trafo),
        )  # fmt: skip
    if len(network.links):
        log.warning("grid %r: %d PyPSA links (DC) ignored", name, len(network.links))
    return net, position


def _bus_numbers(names) -> np.ndarray:
    """The buses' numbers: their names where all are distinct integers, else 0..N-1."""
    try:
        numbers = np.array([int(str(x)) for x in names], dtype=np.int64)
        if len(np.unique(numbers)) == len(numbers):
            return numbers
    except ValueError:
        pass
    return np.arange(len(names), dtype=np.int64)


def grid_from_pypsa(network, name: str, metadata: dict) -> tuple[Grid, dict]:
    """The raw grid of a PyPSA network: its DC model, as :func:`grid_from_net` reads a case.

    Lines: ``x`` in ohm on the bus's ``v_nom``; transformers: ``x`` in pu on ``s_nom``
    (``tap_ratio`` 1; ``phase_shift`` as MATPOWER's shift); ratings ``s_nom`` (MVA).
    Generators whose ``carrier`` is a variable renewable (wind, solar, ...) are
    inverter-connected static generators, the others synchronous machines (the ``Slack``
    one the reference). The injections are the first snapshot's ``p_set`` of the
    generators and loads (MW, on a 100 MVA base), balanced later like a case's.

    Returns
    -------
    grid : Grid
        The raw grid (unbalanced, unreduced); ``metadata['bus_names']`` lists PyPSA's
        bus names in bus order.
    branches : dict
        Per-branch data, as :func:`grid_from_net` returns them.
    """
    import pandapower as pp

    net, position = _net_of(network, name)
    n = len(position)
    gens, loads = network.generators, network.loads
    if not len(gens):
        raise GridError(f"grid {name!r}: the PyPSA network has no generators")
    p_gen = _first_snapshot(network, "Generator", gens)
    p_load = _first_snapshot(network, "Load", loads)  # consumption (MW)
    renewable_gen = np.array([_is_renewable_fuel(str(c).lower()) for c in gens["carrier"]])
    slack = np.flatnonzero(gens["control"].to_numpy() == "Slack")
    slack = int(slack[0]) if len(slack) else int(np.flatnonzero(~renewable_gen)[0])
    for k, (gen, row) in enumerate(gens.iterrows()):
        bus, p_nom = position[row.bus], float(row.p_nom)
        if renewable_gen[k]:
            pp.create_sgen(net, bus, p_mw=p_gen[k], sn_mva=p_nom or None, name=str(gen))
        else:
            pp.create_gen(
                net, bus, p_mw=p_gen[k], max_p_mw=p_nom, sn_mva=p_nom or np.nan,
                slack=k == slack, name=str(gen),
            )  # fmt: skip
    for k, (load, row) in enumerate(loads.iterrows()):
        pp.create_load(net, position[row.bus], p_mw=p_load[k], name=str(load))
    at = np.array([position[b] for b in gens["bus"]], dtype=np.int64)
    at_load = np.array([position[b] for b in loads["bus"]], dtype=np.int64)
    dispatch = FileDispatch(
        generation_mw=np.bincount(at, weights=p_gen, minlength=n),
        demand_mw=np.bincount(at_load, weights=p_load, minlength=n) if len(loads) else np.zeros(n),
        n_generators=len(gens),
        renewable=np.bincount(at[renewable_gen], minlength=n) > 0,
    )
    grid, branches = grid_from_net(net, name, metadata, dispatch)
    names = [str(b) for b in network.buses.index]
    return grid.replace(metadata={"bus_names": names}), branches
