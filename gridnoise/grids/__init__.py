"""Grid models: shipped transmission cases, MATPOWER files, pandapower JSON nets, PyPSA
networks, synthetic graphs.

Every bus keeps the case's integer bus number (``Grid.bus_numbers``), the ``node`` coordinate
of results. See :func:`load_grid`.
"""

from ._catalog import CATALOG, CaseInfo, case_info
from ._load import load_grid, load_raw, source_kind
from ._model import Grid, GridError
from ._prepare import (
    KronMode,
    Preparation,
    balance,
    check_definite,
    check_islands,
    kron_reduce_grid,
    merge_buses,
    prepare,
)
from ._synthetic import random_geometric, ring, square_lattice

__all__ = [
    "CATALOG",
    "CaseInfo",
    "Grid",
    "GridError",
    "KronMode",
    "Preparation",
    "balance",
    "case_info",
    "check_definite",
    "check_islands",
    "kron_reduce_grid",
    "load_grid",
    "load_raw",
    "merge_buses",
    "prepare",
    "random_geometric",
    "ring",
    "source_kind",
    "square_lattice",
]
