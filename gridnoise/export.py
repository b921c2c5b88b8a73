"""A store as one NetCDF-4 file (``gridnoise export STORE out.nc``).

``Dataset.to_netcdf`` picks its format from the libraries it finds: without netCDF4 or
h5netcdf it writes NetCDF-3 silently, which has no 64-bit integers (the case's bus
numbers are cast to 32 bits) and no variable-length strings. :func:`export_netcdf` always
writes NetCDF-4 through h5netcdf: every variable and coordinate with its dtype (64-bit
integers kept; booleans as 8-bit integers marked ``dtype: bool``, which xarray reads back as
booleans), its fill value and attributes, compressed with zlib; the store's attributes; the
run records as the attribute ``runs`` (JSON) of the group ``_sweep``, as in the store.
The file is written beside its path and renamed into place when whole.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

__all__ = ["NETCDF_ENGINE", "export_netcdf", "netcdf_attrs"]

#: The library that writes the file (NetCDF-4 is HDF5 underneath).
NETCDF_ENGINE = "h5netcdf"
#: zlib level of the variables (4: most of level 9's gain at a fraction of its time).
_COMPLEVEL = 4
#: Encoding keys carried from the store: the stored dtype and fill value.
_KEPT_ENCODING = ("dtype", "_FillValue")


def _attr(value: Any) -> Any:
    """An attribute value NetCDF holds: a string, a number or a 1-D array of numbers."""
    if isinstance(value, bool | np.bool_):
        return np.int8(value)  # NetCDF has no boolean attributes
    if isinstance(value, str | int | float | np.number):
        return value
    if (
        isinstance(value, list | tuple)
        and value
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    ):
        return np.asarray(value)
    return json.dumps(value)  # None, mappings, mixed lists: their JSON text


def netcdf_attrs(attrs: Mapping[Any, Any]) -> dict[str, Any]:
    """``attrs`` with each value as NetCDF holds it (booleans as 0/1, others as JSON text).

    Examples
    --------
    >>> netcdf_attrs({"a": "x", "b": True, "c": [1, 2], "d": {"k": 1}, "e": None})
    {'a': 'x', 'b': np.int8(1), 'c': array([1, 2]), 'd': '{"k": 1}', 'e': 'null'}
    """
    return {str(k): _attr(v) for k, v in attrs.items()}


def _for_netcdf(ds: xr.Dataset) -> tuple[xr.Dataset, dict[str, dict[str, Any]]]:
    """The dataset with NetCDF-4 attributes and strings, and its encoding."""
    out = ds.copy()
    out.attrs = netcdf_attrs(ds.attrs)
    encoding: dict[str, dict[str, Any]] = {}
    for name, var in ds.variables.items():
        enc: dict[str, Any] = {}
        if var.dtype.kind in "TUO":  # numpy's variable-width strings: as Python str
            out[name] = var.astype(object) if var.dtype.kind == "T" else var
        else:
            enc = {k: var.encoding[k] for k in _KEPT_ENCODING if k in var.encoding}
            if name in ds.dims:  # a coordinate variable has no missing values (CF)
                enc["_FillValue"] = None
            if var.ndim:
                enc.update(zlib=True, complevel=_COMPLEVEL)
        out[name].attrs = netcdf_attrs(var.attrs)
        out[name].encoding = {}
        encoding[str(name)] = enc
    return out, encoding


def export_netcdf(ds: xr.Dataset, path: str | os.PathLike[str], runs: list | None = None) -> Path:
    """Write a store's dataset to one NetCDF-4 file at ``path`` (replacing a file there).

    Parameters
    ----------
    ds : xarray.Dataset
        The store, e.g. :func:`sweep.open_store`; read chunk by chunk (dask), never whole.
    path : path
        The ``.nc`` file to write; its folder must exist.
    runs : list, optional
        The store's run records (:func:`sweep.read_runs`), written as the JSON attribute
        ``runs`` of the group ``_sweep``.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written; nothing is left at ``path`` then (a file that was
        there stays as it was).
    """
    path = Path(path)
    data, encoding = _for_netcdf(ds)
    tmp = path.with_name(f".{path.name}.writing-{uuid.uuid4().hex[:8]}")
    try:
        data.to_netcdf(tmp, format="NETCDF4", engine=NETCDF_ENGINE, encoding=encoding)
        if runs is not None:
            log = xr.Dataset(attrs={"runs": json.dumps(runs)})
            log.to_netcdf(tmp, mode="a", group="_sweep", engine=NETCDF_ENGINE)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
