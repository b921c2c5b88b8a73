"""Load a grid by name or file path and prepare it."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from gridnoise.options import KronMode

from ._catalog import case_info
from ._model import Grid
from ._pandapower import grid_from_net, net_from_case, net_from_matpower_file
from ._prepare import Preparation, prepare

__all__ = ["load_grid", "load_raw"]

log = logging.getLogger(__name__)


def load_raw(spec: str | Path) -> tuple[Grid, dict]:
    """Read a case without preparing it (unbalanced, unreduced): ``(grid, branches)``.

    ``spec`` is a shipped case name (``gridnoise grids`` lists them) or a path to a
    MATPOWER ``.m`` file.
    """
    spec_s = str(spec)
    if spec_s.lower().endswith(".m") or Path(spec_s).suffix or Path(spec_s).exists():
        path = Path(spec_s)
        net, dispatch = net_from_matpower_file(path)
        meta = dict(source=f"MATPOWER file {path}", licence="user data", citation="")
        return grid_from_net(net, path.stem, meta, dispatch)
    info = case_info(spec_s)
    net = net_from_case(info.loader)
    meta = dict(
        source=info.source,
        licence=info.licence,
        citation=info.citation,
        pandapower_loader=info.loader,
    )
    return grid_from_net(net, info.name, meta)


def load_grid(
    spec: str | Path, *, kron: KronMode | str = KronMode.NEGATIVE, merge_below: float | None = None
) -> Grid:
    """Load and prepare a grid for the swing equations.

    Parameters
    ----------
    spec : str or Path
        A shipped case name (``gb``, ``pegase1354``, ``pegase2869``, ``pegase9241``,
        ``case118``, ``case300``, ``iceland``) or a MATPOWER ``.m`` file.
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
    grid, branches = load_raw(spec)
    grid = prepare(grid, branches, prep)
    log.info(
        "loaded %s: %d buses, %d branches in %.2f s",
        grid.name,
        grid.n_buses,
        grid.n_branches,
        time.perf_counter() - t0,
    )
    return grid
