"""The Zarr (v3) store of a sweep: skeleton creation, identity checks, run log.

:func:`sweep._prepare.prepare_store` creates a store or reopens one
(:func:`sweep._repair.reopen_store`) with these.

The skeleton (every variable, coordinate and attribute, no data chunks) is built
in a temporary directory and renamed into place, so a store either does not
exist or opens; its metadata is consolidated once, at creation. Variables of
jobs not done read as their fill value (NaN for floats). Run records (wall
times, workers) go to the attributes of the ``_sweep`` subgroup, which is not
part of the dataset, so that the dataset itself is a function of the sweep's
configuration only.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import glob
import json
import logging
import os
import platform
import re
import shutil
import uuid
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import dask.array as da
import numpy as np
import xarray as xr
import zarr

from ._errors import DifferentSweepError, StoreMismatchError
from ._hashing import digest, to_builtin
from ._layout import CHUNK_COMPRESSORS, COMPLETE_CHUNKS, ResultSchema, choose_shards
from ._manifest import (
    MANIFEST_ATTR,
    ManifestError,
    read_document,
    read_manifest,
    refresh_documents,
    snapshot,
    write_manifest,
)
from ._space import ParameterSpace

__all__ = [
    "FORMAT",
    "INPUTS_ATTR",
    "LOG_GROUP",
    "check_identity",
    "create_store",
    "open_checked",
    "quiet_zarr",
    "read_runs",
    "structure_fingerprint",
    "write_run",
]

logger = logging.getLogger(__name__)

FORMAT = "sweep-store/1"
LOG_GROUP = "_sweep"
#: Root attribute: ``{path: SHA-256}`` (JSON) of the files the sweep's jobs read.
INPUTS_ATTR = "sweep_inputs"
_STRING = np.dtypes.StringDType()
#: The job messages over the space dims (a coordinate in stores written since it is one).
ERROR = "error"
#: ``{name: (long_name, fill, dtype)}`` of the job status arrays over the space dims.
MASKS: dict[str, tuple[str, Any, Any]] = {
    "done": ("job finished and its results written", False, bool),
    "failed": ("job raised; its message is in `error`", False, bool),
    ERROR: ("error message of the failed job, empty if none", "", _STRING),
}
#: The consolidated metadata of a group without members, as zarr writes it.
_EMPTY_CONSOLIDATED = {"kind": "inline", "must_understand": False, "metadata": {}}


@contextmanager
def quiet_zarr() -> Iterator[None]:
    """Silence zarr's by-design warnings: consolidated v3 metadata, fixed-width strings
    (the axis labels: NumPy ``<U``, so they read back as plain ``str``), and the manifest
    file found where zarr looks for groups and arrays."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Consolidated metadata is currently not part")
        warnings.filterwarnings("ignore", message=r"The data type \(FixedLengthUTF32")
        # the manifest, a file among the run records' group (zarr lists it, not ours)
        warnings.filterwarnings("ignore", message="Object at manifest.json is not recognized")
        yield


def store_array(group: zarr.Group, name: str) -> zarr.Array:
    """The array ``name`` of a sweep store's group (a store's members are all arrays)."""
    member = group[name]
    if not isinstance(member, zarr.Array):
        raise StoreMismatchError(f"{name!r} is a group, not an array of a sweep store")
    return member


def structure_fingerprint(space: ParameterSpace, schema: ResultSchema) -> str:
    """Digest of what fixes the store's layout and contents: axes, seed, draws, schema."""
    return digest({"space": space.fingerprint(), "schema": schema.describe()})


def _combined(structure: str, config: str | None) -> str:
    return digest({"structure": structure, "config": config or ""})


def _versions() -> str:
    found = {"python": platform.python_version()}
    for pkg in ("numpy", "xarray", "zarr", "dask", "distributed"):
        try:
            found[pkg] = version(pkg)
        except PackageNotFoundError:  # pragma: no cover - all are dependencies
            pass
    return json.dumps(found, sort_keys=True)


def _root_attrs(
    space: ParameterSpace,
    schema: ResultSchema,
    attrs: Mapping[str, Any],
    config_fp: str | None,
    inputs: Mapping[str, str],
) -> dict[str, Any]:
    bad = sorted(k for k in attrs if not isinstance(k, str) or k.startswith("sweep_"))
    if bad:
        raise ValueError(f"attrs keys {bad} are not strings or use the reserved prefix 'sweep_'")
    root = {}
    for key, value in attrs.items():
        try:
            root[key] = to_builtin(value)
        except TypeError as exc:
            raise ValueError(f"attrs[{key!r}]: {exc}") from None
    structure = structure_fingerprint(space, schema)
    root.update(
        sweep_format=FORMAT,
        sweep_fingerprint=_combined(structure, config_fp),
        sweep_config_fingerprint=config_fp or "",
        sweep_structure_fingerprint=structure,
        sweep_root_seed=space.seed,
        sweep_space=json.dumps(space.describe(), sort_keys=True),
        sweep_depends_on=json.dumps({v.name: list(v.space_dims) for v in schema.variables}),
        sweep_created=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        sweep_versions=_versions(),
    )
    root[COMPLETE_CHUNKS[0]] = COMPLETE_CHUNKS[1]
    root[MANIFEST_ATTR[0]] = MANIFEST_ATTR[1]
    root[INPUTS_ATTR] = json.dumps(dict(inputs), sort_keys=True)
    return root


#: Arrays the engine writes as jobs finish: never derived from the sweep's definition,
#: even where the store makes one of them a coordinate.
STATUS_ARRAYS = ("done", "failed", "error")


def derived_coordinates(ds: xr.Dataset) -> tuple[str, ...]:
    """The coordinates of a store's skeleton that its definition fixes (axis labels, the
    template's coordinates): all but the job status arrays."""
    return tuple(sorted(str(c) for c in ds.coords if str(c) not in STATUS_ARRAYS))


def _add_shards(encoding: dict, shape: tuple[int, ...], dtype: np.dtype) -> None:
    """Store tiny chunks of fixed-size dtypes several to a file (see choose_shards)."""
    if dtype.kind in "biufc":
        shards = choose_shards(shape, encoding["chunks"], dtype.itemsize)
        if shards is not None:
            encoding["shards"] = shards


def _skeleton(
    space: ParameterSpace,
    schema: ResultSchema,
    template: xr.Dataset,
    chunks: tuple[int, ...],
    attrs: dict[str, Any],
) -> tuple[xr.Dataset, dict]:
    """A lazy dataset of fill values and its zarr encoding (chunks, fill values)."""
    size = dict(zip(space.dims, space.shape, strict=True))
    chunk = dict(zip(space.dims, chunks, strict=True))
    coords: dict[str, tuple[Any, ...]] = {
        a.name: (a.name, a.coordinate(), a.coordinate_attrs()) for a in space.axes
    }
    for a in space.axes:  # non-dimension coordinates along an axis
        for key, column in getattr(a, "extra_coordinates", dict)().items():
            coords[key] = (a.name, column)
    data_vars: dict[str, tuple[Any, ...]] = {}
    encoding: dict[str, dict[str, Any]] = {}
    for v in schema.variables:
        shape = tuple(size[d] for d in v.space_dims) + v.shape
        data = da.full(shape, v.fill, dtype=v.dtype, chunks=-1)  # never computed
        data_vars[v.name] = (v.space_dims + v.dims, data, v.attrs)
        encoding[v.name] = {
            "chunks": tuple(chunk[d] for d in v.space_dims) + tuple(max(n, 1) for n in v.shape)
        }
        _add_shards(encoding[v.name], shape, v.dtype)
        if v.dtype.kind in "fc" or "_FillValue" in template[v.name].encoding:
            encoding[v.name]["_FillValue"] = v.fill
            encoding[v.name]["fill_value"] = v.fill  # chunks never written read as it too
    for name, (long_name, fill, dtype) in MASKS.items():
        mask = (
            space.dims,
            da.full(space.shape, fill, dtype=dtype, chunks=-1),
            {"long_name": long_name},
        )
        # the messages are a coordinate: ``ds.where(ds.done)`` masks numbers, not strings
        (coords if name == ERROR else data_vars)[name] = mask
        encoding[name] = {"chunks": chunks}
        _add_shards(encoding[name], space.shape, np.dtype(dtype))
    ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    ds = ds.assign_coords(template.coords.to_dataset().coords)
    for var in ds.variables:  # checksummed chunks (verified on every read)
        encoding.setdefault(str(var), {})["compressors"] = CHUNK_COMPRESSORS
    return ds, encoding


def create_store(
    path: Path,
    space: ParameterSpace,
    schema: ResultSchema,
    template: xr.Dataset,
    chunks: tuple[int, ...],
    *,
    attrs: Mapping[str, Any],
    config_fingerprint: str | None,
    inputs: Mapping[str, str] | None = None,
) -> None:
    """Create the skeleton of a store at ``path``, replacing what is there.

    The new store is written beside ``path`` and renamed into place; a store
    already at ``path`` is renamed away first and deleted last, so that a crash
    at any moment leaves either the old store, the new one, or none. Its manifest
    (:mod:`sweep._manifest`) is written last, before the rename.
    """
    root_attrs = _root_attrs(space, schema, attrs, config_fingerprint, inputs or {})
    ds, encoding = _skeleton(space, schema, template, chunks, root_attrs)
    tmp = path.with_name(f".{path.name}.creating-{uuid.uuid4().hex[:8]}")
    with quiet_zarr():
        ds.to_zarr(
            tmp, mode="w-", compute=False, consolidated=False, zarr_format=3, encoding=encoding
        )
        zarr.open_group(str(tmp / LOG_GROUP), mode="w", zarr_format=3, attributes={"runs": []})
        zarr.consolidate_metadata(str(tmp))  # with `_sweep`: xr.open_zarr(group=...) opens it
    manifest = snapshot(
        tmp, chunks=chunks, arrays=map(str, ds.variables), coordinates=derived_coordinates(ds)
    )
    write_manifest(tmp, manifest)
    old = None
    if path.exists():
        old = path.with_name(f".{path.name}.old-{uuid.uuid4().hex[:8]}")
        path.rename(old)
    tmp.rename(path)
    if old is not None:
        shutil.rmtree(old)
    logger.info("created store %s (%d jobs, chunks %s)", path, space.size, chunks)


def _describe_difference(
    stored: Mapping[str, Any], space: ParameterSpace, structure: str, config_fp: str | None
) -> str:
    parts = []
    if stored.get("sweep_config_fingerprint", "") != (config_fp or ""):
        parts.append(
            f"config fingerprint {stored.get('sweep_config_fingerprint')!r} in the "
            f"store, {config_fp!r} now"
        )
    if stored.get("sweep_structure_fingerprint") != structure:
        before = json.loads(stored.get("sweep_space", "{}") or "{}")
        if before != space.describe():
            parts.append("the parameter space differs")  # both can be long: not spelt out
        else:
            parts.append("the result template, variable dependencies or random draws differ")
    return "; ".join(parts) or "fingerprints differ"


def check_identity(
    path: Path,
    stored: Mapping[str, Any],
    space: ParameterSpace,
    schema: ResultSchema,
    config_fingerprint: str | None,
) -> None:
    """Refuse a store whose root attributes ``stored`` are not those of this sweep.

    Raises
    ------
    StoreMismatchError
        If they are not a sweep store's; DifferentSweepError if of another sweep.
    """
    if stored.get("sweep_format") != FORMAT:
        raise StoreMismatchError(
            f"{path} exists and is not a sweep store "
            f"(sweep_format={stored.get('sweep_format')!r}); "
            "remove it or choose another path"
        )
    structure = structure_fingerprint(space, schema)
    if stored.get("sweep_fingerprint") != _combined(structure, config_fingerprint):
        if not _same_but_descriptions(path, stored, space, schema, config_fingerprint):
            why = _describe_difference(stored, space, structure, config_fingerprint)
            raise DifferentSweepError(str(path), why)
        logger.info(
            "%s: resuming a store whose variables' attributes (units, long names) an "
            "earlier version wrote; they are kept as they are",
            path,
        )


def open_checked(
    path: Path, space: ParameterSpace, schema: ResultSchema, config_fingerprint: str | None
) -> zarr.Group:
    """Open an existing store for resuming, refusing one of a different sweep.

    Raises
    ------
    StoreMismatchError
        If ``path`` is not a sweep store, or its fingerprint differs.
    """
    try:
        with quiet_zarr():
            group = zarr.open_group(str(path), mode="r+")
        stored = group.attrs.asdict()
    except (FileNotFoundError, ValueError, KeyError, zarr.errors.BaseZarrError) as exc:
        raise StoreMismatchError(
            f"{path} exists and is not a sweep store ({exc}); remove it or choose another path"
        ) from exc
    check_identity(path, stored, space, schema, config_fingerprint)
    return group


#: Attributes xarray adds to a variable it writes (not the template's own).
_WRITTEN_ATTRS = frozenset({"coordinates", "_FillValue"})


def _same_but_descriptions(
    path: Path,
    stored: Mapping[str, Any],
    space: ParameterSpace,
    schema: ResultSchema,
    config_fp: str | None,
) -> bool:
    """Whether the store is this sweep's but for the variables' attributes.

    Attributes describe (units, long names); a store written before they were reworded
    is the same sweep when, with the attributes it holds in place of the template's, its
    fingerprint is recomputed exactly. False where the arrays' documents cannot be read.
    """
    try:
        with quiet_zarr():
            group = zarr.open_group(str(path), mode="r")
    except (FileNotFoundError, ValueError, KeyError, zarr.errors.BaseZarrError):
        return False
    specs = []
    for v in schema.variables:
        try:
            member = group.get(v.name)
        except (ValueError, KeyError, zarr.errors.BaseZarrError):
            return False
        if not isinstance(member, zarr.Array):
            return False
        attrs = {k: a for k, a in member.attrs.asdict().items() if k not in _WRITTEN_ATTRS}
        specs.append(dataclasses.replace(v, attrs=attrs))
    then = dataclasses.replace(schema, variables=tuple(specs))
    structure = structure_fingerprint(space, then)
    return stored.get("sweep_fingerprint") == _combined(structure, config_fp)


def _is_sweep_store(path: Path) -> bool:
    """The root document says so, or (root damaged) the store's intact manifest does."""
    try:
        meta = json.loads((path / "zarr.json").read_text())
        if isinstance(meta, dict) and meta.get("attributes", {}).get("sweep_format") == FORMAT:
            return True
    except (OSError, ValueError, AttributeError):
        pass
    try:
        manifest = read_manifest(path)
    except (ManifestError, OSError):
        return False
    return manifest is not None and manifest.attributes.get("sweep_format") == FORMAT


#: zarr's temporary chunk files (``<key>.<uuid4 hex>.partial``, renamed into place when whole)
_ZARR_PARTIAL = re.compile(r"\.[0-9a-f]{32}\.partial$")
#: our temporary stores beside ``path`` (:func:`create_store`)
#: and the derived skeletons of sweep._repair (``tempfile`` names: 8 of [a-z0-9_])
_OUR_TEMPS = re.compile(r"\.(?:(?:creating|old)-[0-9a-f]{8}|derived-[0-9a-z_]{8})$")


def _remove_debris(path: Path) -> None:
    """Remove what a killed writer left, and nothing else.

    Only inside a verified sweep store (``path``), only zarr's temporary chunk files
    (``*.<32 hex digits>.partial``) in the store's own variable folders; beside it, only
    this module's temporary stores ``.<name>.creating-<8 hex>`` / ``.<name>.old-<8 hex>``
    and a reopening's derived skeleton ``.<name>.derived-<8 characters>``.
    """
    if _is_sweep_store(path):
        for folder in [path, *(p for p in path.iterdir() if (p / "zarr.json").is_file())]:
            for partial in folder.rglob("*.partial"):
                if _ZARR_PARTIAL.search(partial.name) and partial.is_file():
                    partial.unlink(missing_ok=True)
    prefix = f".{path.name}"
    for debris in path.parent.glob(f"{glob.escape(prefix)}.*"):
        if _OUR_TEMPS.fullmatch(debris.name[len(prefix) :]) and debris.is_dir():
            shutil.rmtree(debris, ignore_errors=True)


def _kind(path: Path) -> str:
    """``"new"`` (missing or an empty folder), ``"store"`` (a sweep store), ``"damaged"``
    (the folders of one, but neither its root document nor its manifest readable) or
    ``"other"``."""
    if not path.exists() and not path.is_symlink():
        return "new"
    if path.is_dir() and not any(path.iterdir()):
        return "new"
    if _is_sweep_store(path):
        return "store"
    looks = all((path / name / "zarr.json").exists() for name in ("done", "failed", "error"))
    return "damaged" if looks and (path / LOG_GROUP).is_dir() else "other"


def read_runs(path: Path) -> list[dict[str, Any]]:
    """Run records of a store (one per ``run_sweep`` call), oldest first."""
    try:
        group = zarr.open_group(str(Path(path) / LOG_GROUP), mode="r")
    except (FileNotFoundError, zarr.errors.BaseZarrError):
        return []
    return _runs(group)


def _runs(group: zarr.Group) -> list[Any]:
    runs = group.attrs.get("runs", [])
    return list(runs) if isinstance(runs, list) else []


def write_run(path: Path, record: Mapping[str, Any], index: int | None = None) -> int:
    """Append a run record (or replace record ``index``); returns its index."""
    group = zarr.open_group(str(Path(path) / LOG_GROUP), mode="a", zarr_format=3)
    runs = _runs(group)
    if index is None or index >= len(runs):
        runs.append(to_builtin(dict(record)))
        index = len(runs) - 1
    else:
        runs[index] = to_builtin(dict(record))
    group.attrs["runs"] = runs
    _update_consolidated_log(Path(path))
    refresh_documents(path)
    return index


def _update_consolidated_log(path: Path) -> None:
    """Keep the consolidated copy of the run records current: only the ``_sweep`` entry
    of the root document changes (the arrays' entries stay those verified at reopening,
    whatever happened to the arrays' own documents since)."""
    root, log = read_document(path / "zarr.json"), read_document(path / LOG_GROUP / "zarr.json")
    entries = ((root or {}).get("consolidated_metadata") or {}).get("metadata")
    if not isinstance(entries, dict) or log is None:
        logger.warning("store %s: root metadata unreadable; a resume rebuilds it", path)
        return
    entries[LOG_GROUP] = {**log, "consolidated_metadata": _EMPTY_CONSOLIDATED}
    tmp = path / f".zarr.json.{uuid.uuid4().hex[:8]}.tmp"
    tmp.write_text(json.dumps(root, indent=2, allow_nan=True))
    os.replace(tmp, path / "zarr.json")


def store_path(store: str | os.PathLike[str]) -> Path:
    """Absolute path of a local store, symbolic links resolved (one store, one name)."""
    text = os.fspath(store)
    if "://" in text:
        raise ValueError(f"only local stores are supported, got {text!r}")
    return Path(text).expanduser().resolve()
