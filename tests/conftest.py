"""Shared fixtures: shipped grids are loaded once per session (pandapower is slow to load)."""

from __future__ import annotations

import functools
import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@functools.cache
def _grid(name: str, kron: str = "negative", merge_below: float | None = None):
    from gridnoise.grids import load_grid

    return load_grid(name, kron=kron, merge_below=merge_below)


@functools.cache
def _op(name: str):
    from gridnoise.operating_point import solve_operating_point

    return solve_operating_point(_grid(name))


@pytest.fixture(scope="session")
def shipped_grid():
    """``shipped_grid(name, kron=..., merge_below=...)``: a cached prepared shipped grid."""
    return _grid


@pytest.fixture(scope="session")
def operating_point():
    """``operating_point(name)``: the cached operating point of a shipped grid."""
    return _op


@pytest.fixture(scope="module")
def address():
    """Address of a real local dask cluster (2 single-threaded worker processes), per module."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        yield cluster.scheduler_address


#: Test files that run longest, started first: pytest-xdist (``--dist loadfile``) hands
#: out whole files in collection order, and the SLURM file alone took 8.3 of the 16 min
#: of the last CI run when it started near the end (a real SLURM, three reference
#: sweeps, a walltime kill); begun first, it runs beside the rest.
FIRST = (
    "test_sweep_slurm.py",
    "test_store_guarantees.py",
    "test_types.py",
    "test_fuzz_cli.py",
    "test_cli_conventions.py",
)


def pytest_collection_modifyitems(config, items):
    """Move the files of :data:`FIRST` to the front (in that order; the rest as collected)."""
    rank = {name: i for i, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(FIRST)))
