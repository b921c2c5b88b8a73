"""Load a grid by name or file path and prepare it."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from gridnoise.options import KronMode

from ._catalog import case_info
from ._model import Grid, GridError
from ._pandapower import grid_from_net, net_from_case, net_from_json, net_from_matpower_file
from ._prepare import Preparation, prepare

__all__ = ["SUFFIXES", "load_grid", "load_raw", "source_kind"]

log = logging.getLogger(__name__)


#: The grid sources a path can be: the key of ``grid:`` and the suffixes that infer it.
SUFFIXES = {".m": "file", ".json": "pandapower", ".nc": "pypsa"}


def source_kind(spec: str | Path) -> str:
    """Which source ``spec`` is: ``case`` (a shipped name), ``file`` (MATPOWER),
    ``pandapower`` (JSON) or ``pypsa`` (netCDF), from its suffix.

    Examples
    --------
    >>> source_kind("case118"), source_kind("net.json"), source_kind("grid.nc")
    ('case', 'pandapower', 'pypsa')
    """
    spec_s = str(spec)
    suffix = Path(spec_s).suffix.lower()
    if suffix in SUFFIXES:
        return SUFFIXES[suffix]
    return "file" if suffix or Path(spec_s).exists() else "case"


def load_raw(spec: str | Path, kind: str | None = None) -> tuple[Grid, dict]:
    """Read a case without preparing it (unbalanced, unreduced): ``(grid, branches)``.

    ``spec`` is a shipped case name (``gridnoise grids`` lists them) or a path to a
    MATPOWER ``.m`` file, a pandapower JSON net or a PyPSA netCDF network; ``kind``
    (``case``, ``file``, ``pandapower``, ``pypsa``: the key of ``grid:``) says which,
    default :func:`source_kind`.
    """
    kind = kind or source_kind(spec)
    if kind == "case":
        info = case_info(str(spec))
        meta = dict(
            source=info.source,
            licence=info.licence,
            citation=info.citation,
            pandapower_loader=info.loader,
        )
        return grid_from_net(net_from_case(info.loader), info.name, meta)
    path = Path(spec)
    meta = dict(source=f"{_DESCRIPTION[kind]} {path}", licence="user data", citation="")
    if kind == "file":
        net, dispatch = net_from_matpower_file(path)
        return grid_from_net(net, path.stem, meta, dispatch)
    if kind == "pandapower":
        return grid_from_net(net_from_json(path), path.stem, meta)
    if kind == "pypsa":
        from ._pypsa import grid_from_pypsa, read_pypsa

        return grid_from_pypsa(read_pypsa(path), path.stem, meta)
    raise GridError(f"grid source {kind!r} is not one of case, {', '.join(_DESCRIPTION)}")


_DESCRIPTION = {"file": "MATPOWER file", "pandapower": "pandapower net", "pypsa": "PyPSA network"}


def load_grid(
    spec: str | Path,
    *,
    kind: str | None = None,
    kron: KronMode | str = KronMode.NEGATIVE,
    merge_below: float | None = None,
) -> Grid:
    """Load and prepare a grid for the swing equations.

    Parameters
    ----------
    spec : str or Path
        A shipped case name (``gb``, ``pegase1354``, ``pegase2869``, ``pegase9241``,
        ``case118``, ``case300``, ``iceland``), or the path of a MATPOWER ``.m`` file, a
        pandapower JSON net (``pandapower.to_json``) or a PyPSA netCDF network
        (``Network.export_to_netcdf``; needs the ``pypsa`` extra).
    kind : {'case', 'file', 'pandapower', 'pypsa'}, optional
        Which of these ``spec`` is (the key of ``grid:``); default from the suffix
        (:func:`source_kind`).
    kron : {'negative', 'zero_injection', 'generators', 'none'}
        Kron reduction (default ``negative``: eliminate the zero-injection buses at the ends
        of negative-reactance branches — case300 → 299 buses, iceland → 187,
        pegase9241 → 9,216 — which makes the Laplacian positive semi-definite).
    merge_below : float, optional
        Merge buses joined by branches of reactance below this (pu).

    Returns
    -------
    Grid
        Balanced, connected, positive semi-definite grid; ``metadata`` records each step.

    Raises
    ------
    GridError
        Unknown name (the message lists the available ones), unreadable file, or a grid that
        stays indefinite after the reduction.

    Examples
    --------
    >>> g = load_grid("case118")
    >>> g.n_buses, round(float(abs(g.power.sum())), 12)
    (118, 0.0)
    """
    prep = Preparation(kron=kron, merge_below=merge_below)
    t0 = time.perf_counter()
    grid, branches = load_raw(spec, kind)
    grid = prepare(grid, branches, prep)
    log.info(
        "loaded %s: %d buses, %d branches in %.2f s",
        grid.name,
        grid.n_buses,
        grid.n_branches,
        time.perf_counter() - t0,
    )
    return grid
