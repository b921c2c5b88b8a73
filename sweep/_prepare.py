"""Creating, restarting or reopening the store of a sweep, before its jobs run."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import xarray as xr
import zarr

from ._errors import StoreDamagedError, StoreMismatchError
from ._layout import ResultSchema
from ._manifest import read_manifest
from ._repair import Reopened, reopen_store
from ._space import ParameterSpace
from ._store import _kind, _remove_debris, create_store, open_checked, quiet_zarr

__all__ = ["prepare_store"]

logger = logging.getLogger(__name__)


def prepare_store(
    path: Path,
    space: ParameterSpace,
    schema: ResultSchema,
    template: xr.Dataset,
    chunks: tuple[int, ...],
    *,
    attrs: Mapping[str, Any],
    config_fingerprint: str | None,
    overwrite: bool,
    inputs: Mapping[str, str] | None = None,
) -> tuple[zarr.Group, Reopened]:
    """Create, restart or reopen the store of a sweep (the caller holds its lock).

    Nothing at ``path`` is touched before it is known to be a sweep store (or
    missing, or an empty folder) of this sweep, with the same input files: anything
    else is refused as it is. A store reopened has its metadata and coordinates
    verified and, where damaged, rebuilt (:func:`sweep._repair.reopen_store`).

    Returns
    -------
    zarr.Group
        The root group, open for writing.
    Reopened
        What the reopening found (nothing, for a new store).

    Raises
    ------
    StoreMismatchError
        If ``path`` exists and is not a sweep store, or (unless ``overwrite``)
        holds another sweep, was written from other input files, or cannot be repaired.
    """
    inputs = dict(inputs or {})
    kind = _kind(path)
    if kind == "other":
        what = "a file, not a sweep store" if path.is_file() else "not a sweep store"
        raise StoreMismatchError(
            f"{path} exists and is {what}; nothing was changed: remove it or choose another path"
        )
    if kind == "damaged" and not overwrite:
        raise StoreDamagedError(
            f"store {path}: its root metadata (zarr.json) and its manifest are damaged or "
            "missing, so which sweep it holds cannot be told; nothing was changed: restore "
            "them, or restart the store"
        )
    if kind == "store" and not overwrite:
        reopened = reopen_store(
            path, space, schema, template, config_fingerprint=config_fingerprint, inputs=inputs
        )
        _remove_debris(path)
    else:
        _remove_debris(path)
        if kind != "new":
            logger.info("overwriting store %s", path)
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
        create_store(
            path,
            space,
            schema,
            template,
            chunks,
            attrs=attrs,
            config_fingerprint=config_fingerprint,
            inputs=inputs,
        )
        manifest = read_manifest(path)
        assert manifest is not None  # just written
        reopened = Reopened(True, (), manifest.chunks, manifest.arrays, manifest.coordinates)
    with quiet_zarr():
        return open_checked(path, space, schema, config_fingerprint), reopened
