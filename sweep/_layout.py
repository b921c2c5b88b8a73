"""Store layout: the schema of one job's result, and the chunking of the store.

A *template* (an :class:`xarray.Dataset`) describes one job's result: its
variables with their own dimensions (e.g. ``node``), dtypes, attributes and
coordinates. The store holds each variable over the space dimensions it depends
on followed by its own dimensions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from zarr.codecs import ZstdCodec

from ._errors import TemplateError
from ._hashing import identity
from ._space import RESERVED_NAMES

__all__ = [
    "ResultSchema",
    "VariableSpec",
    "choose_chunks",
    "choose_shards",
    "extract_result",
    "make_schema",
]

#: Target size of one chunk of one variable (bytes) and cap on jobs per chunk.
TARGET_CHUNK_BYTES = 1 << 20
MAX_JOBS_PER_CHUNK = 4096
#: Compressors of every array of a new store: zstd with its frame checksum (xxhash64 of
#: the content, checked on every read), so a damaged chunk fails to read.
CHUNK_COMPRESSORS = (ZstdCodec(level=0, checksum=True),)
#: Root attribute of stores in which every chunk holding a resolved job is written, all-fill
#: ones included (so a missing chunk is damage, not one zarr skipped as empty).
COMPLETE_CHUNKS = ("sweep_chunks", "complete")
#: Chunks smaller than this (bytes) are stored several to a file (Zarr v3 sharding).
MIN_FILE_BYTES = 1 << 16


@dataclass(frozen=True)
class VariableSpec:
    """One result variable.

    Attributes
    ----------
    name : str
        Variable name.
    space_dims : tuple of str
        Space dimensions the variable depends on, in the space's order.
    dims, shape : tuple
        The variable's own dimensions and their lengths (from the template).
    dtype : numpy.dtype
        Stored dtype.
    fill : scalar
        Value of the cells of jobs not done (NaN for floats unless the template's
        ``encoding["_FillValue"]`` says otherwise, 0 for ints, False for bools).
    attrs : dict
        Attributes copied from the template.
    """

    name: str
    space_dims: tuple[str, ...]
    dims: tuple[str, ...]
    shape: tuple[int, ...]
    dtype: np.dtype
    fill: Any
    attrs: dict[str, Any]

    def describe(self) -> dict[str, Any]:
        """JSON description (part of the sweep's fingerprint)."""
        return {
            "name": self.name,
            "space_dims": list(self.space_dims),
            "dims": list(self.dims),
            "shape": list(self.shape),
            "dtype": self.dtype.str,
            "fill": identity(self.fill),
            "attrs": {str(k): identity(v) for k, v in self.attrs.items()},
        }


@dataclass(frozen=True)
class ResultSchema:
    """What a job must return: the variables and the values of the template's
    dimension coordinates (small and cheap to send to workers)."""

    variables: tuple[VariableSpec, ...]
    dim_coords: dict[str, np.ndarray]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    def describe(self) -> dict[str, Any]:
        """JSON description (part of the sweep's fingerprint)."""
        coords = {k: [c.dtype.kind, identity(c)] for k, c in self.dim_coords.items()}
        return {"variables": [v.describe() for v in self.variables], "coords": coords}


def _fill_value(name: str, var: xr.DataArray) -> Any:
    dtype = var.dtype
    if dtype.kind not in "biufc":
        raise TemplateError(
            f"template variable {name!r} has dtype {dtype}; "
            "only bool, integer, float and complex results can be stored"
        )
    if "_FillValue" in var.encoding:
        return dtype.type(var.encoding["_FillValue"])
    if dtype.kind in "fc":
        return dtype.type(np.nan)
    return dtype.type(0)


def make_schema(
    template: xr.Dataset,
    space_dims: Sequence[str],
    depends_on: Mapping[str, Sequence[str]] | None = None,
) -> ResultSchema:
    """Check a template and derive the result schema.

    Parameters
    ----------
    template : xarray.Dataset
        One job's result: data variables with their own dimensions and dtypes
        (values are ignored), coordinates of those dimensions.
    space_dims : sequence of str
        The sweep's dimensions.
    depends_on : mapping, optional
        ``{variable: space dims}`` for variables that depend on a subset of the
        space dimensions only; the others depend on all of them.

    Returns
    -------
    ResultSchema

    Raises
    ------
    TemplateError
        If the template is empty, uses a reserved or space dimension name, holds
        an unsupported dtype, or ``depends_on`` names unknown variables or dims.
    """
    if not isinstance(template, xr.Dataset):
        raise TemplateError(f"template must be an xarray.Dataset, got {type(template).__name__}")
    if not template.data_vars:
        raise TemplateError("template has no data variables")
    space_dims = tuple(space_dims)
    depends_on = dict(depends_on or {})
    unknown = sorted(set(depends_on) - set(map(str, template.data_vars)))
    if unknown:
        raise TemplateError(f"depends_on names variables not in the template: {unknown}")
    clash = sorted(
        (set(map(str, template.dims)) | set(map(str, template.variables)))
        & (set(space_dims) | RESERVED_NAMES)
    )
    if clash:
        raise TemplateError(
            f"template names {clash} clash with the space dimensions "
            f"{list(space_dims)} or the reserved names {sorted(RESERVED_NAMES)}"
        )
    specs = []
    for name, var in template.data_vars.items():
        deps = depends_on.get(str(name), space_dims)
        deps = (deps,) if isinstance(deps, str) else tuple(deps)
        bad = sorted(set(deps) - set(space_dims))
        if bad:
            raise TemplateError(
                f"depends_on[{name!r}] names {bad}, not space dimensions {list(space_dims)}"
            )
        specs.append(
            VariableSpec(
                name=str(name),
                space_dims=tuple(d for d in space_dims if d in deps),
                dims=tuple(str(d) for d in var.dims),
                shape=tuple(var.shape),
                dtype=var.dtype,
                fill=_fill_value(str(name), var),
                attrs=dict(var.attrs),
            )
        )
    dim_coords = {str(d): np.asarray(template[d].values) for d in template.indexes}
    return ResultSchema(variables=tuple(specs), dim_coords=dim_coords)


def choose_chunks(
    space_shape: Sequence[int], bytes_per_job: int, jobs_per_chunk: int | None = None
) -> tuple[int, ...]:
    """Chunk shape along the space dimensions: contiguous blocks of jobs in C order.

    Trailing dimensions are taken whole while the block stays within the budget,
    then the next dimension is split; so a chunk is a contiguous run of flat job
    positions and a sweep submitted in C order fills chunk after chunk.

    Parameters
    ----------
    space_shape : sequence of int
        Length of each space dimension.
    bytes_per_job : int
        Bytes one job adds to the largest variable (bytes).
    jobs_per_chunk : int, optional
        Budget of jobs per chunk. Default: as many as fit in
        ``TARGET_CHUNK_BYTES`` (1 MiB), at most ``MAX_JOBS_PER_CHUNK``.

    Examples
    --------
    >>> choose_chunks((2, 3, 1000), bytes_per_job=8, jobs_per_chunk=4096)
    (1, 3, 1000)
    >>> choose_chunks((10, 10), bytes_per_job=8, jobs_per_chunk=25)
    (2, 10)
    """
    if jobs_per_chunk is None:
        jobs_per_chunk = TARGET_CHUNK_BYTES // max(int(bytes_per_job), 1)
        jobs_per_chunk = min(max(jobs_per_chunk, 1), MAX_JOBS_PER_CHUNK)
    if int(jobs_per_chunk) < 1:
        raise ValueError(f"jobs_per_chunk must be >= 1, got {jobs_per_chunk}")
    budget = int(jobs_per_chunk)
    chunks = [1] * len(space_shape)
    for d in reversed(range(len(space_shape))):
        if budget >= space_shape[d]:
            chunks[d] = int(space_shape[d])
            budget //= max(int(space_shape[d]), 1)
        else:
            chunks[d] = budget
            break
    return tuple(chunks)


def choose_shards(
    shape: Sequence[int], chunks: Sequence[int], itemsize: int
) -> tuple[int, ...] | None:
    """Shard shape for an array whose chunks are tiny, or None to store one chunk per file.

    A variable much smaller per job than the largest one (a scalar beside a profile, the
    ``done`` mask) shares its chunk grid, so its chunks would be files of a few bytes or
    KB. Its shards group whole consecutive chunks (C order: the split dimension first,
    then those before it) into files of about :data:`TARGET_CHUNK_BYTES`; the writer still
    writes chunk by chunk.

    Examples
    --------
    >>> choose_shards((1000, 100), (2, 100), itemsize=8)
    (1000, 100)
    >>> choose_shards((100_000, 100), (2, 100), itemsize=1)
    (10484, 100)
    >>> choose_shards((10, 8192), (2, 8192), itemsize=8) is None  # 128 KB chunks
    True
    """
    chunk_bytes = itemsize * math.prod(chunks)
    if chunk_bytes >= MIN_FILE_BYTES or not shape:
        return None
    factor = max(TARGET_CHUNK_BYTES // max(chunk_bytes, 1), 1)
    grown = list(chunks)
    for d in reversed(range(len(shape))):
        if factor <= 1:
            break
        n_chunks = math.ceil(shape[d] / chunks[d])
        if n_chunks <= 1:
            continue
        k = min(factor, n_chunks)
        grown[d] = chunks[d] * k
        factor //= k
    shards = tuple(grown)
    return None if shards == tuple(chunks) else shards


def bytes_per_job(schema: ResultSchema) -> int:
    """Largest number of bytes a job adds to one variable."""
    return max(v.dtype.itemsize * math.prod(v.shape) for v in schema.variables)


def extract_result(
    result: xr.Dataset | Mapping[str, Any], schema: ResultSchema
) -> dict[str, np.ndarray]:
    """Check one job's result against the schema and return its arrays.

    Parameters
    ----------
    result : xarray.Dataset or mapping of str to array-like
        What the job returned. Dataset variables are transposed to the template's
        dimension order; dimension coordinates, if present, must equal the
        template's.
    schema : ResultSchema

    Returns
    -------
    dict of str to numpy.ndarray
        One array per template variable, with the template's shape and dtype.

    Raises
    ------
    TemplateError
        With one message naming the first mismatch.
    """
    if isinstance(result, xr.Dataset):
        names = set(map(str, result.data_vars))
    elif isinstance(result, Mapping):
        names = set(map(str, result))
    else:
        raise TemplateError(f"job returned {type(result).__name__}, expected an xarray.Dataset")
    missing, extra = sorted(set(schema.names) - names), sorted(names - set(schema.names))
    if missing or extra:
        raise TemplateError(
            f"job result variables differ from the template: missing {missing}, unexpected {extra}"
        )
    if isinstance(result, xr.Dataset):
        for dim, coord in schema.dim_coords.items():
            if dim in result.indexes and not np.array_equal(result[dim].values, coord):
                raise TemplateError(f"job result coordinate {dim!r} differs from the template's")
    return {spec.name: _extract_var(result[spec.name], spec) for spec in schema.variables}


def _extract_var(value: Any, spec: VariableSpec) -> np.ndarray:
    if isinstance(value, xr.DataArray):
        if set(value.dims) != set(spec.dims) or value.ndim != len(spec.dims):
            raise TemplateError(
                f"job result variable {spec.name!r} has dims {value.dims}, template has {spec.dims}"
            )
        value = value.transpose(*spec.dims).values
    arr = np.asarray(value)
    if arr.shape != spec.shape:
        raise TemplateError(
            f"job result variable {spec.name!r} has shape {arr.shape}, template has {spec.shape}"
        )
    if arr.dtype != spec.dtype and not np.can_cast(arr.dtype, spec.dtype, "same_kind"):
        raise TemplateError(
            f"job result variable {spec.name!r} has dtype {arr.dtype}, "
            f"which does not cast to the template's {spec.dtype}"
        )
    return np.asarray(arr, dtype=spec.dtype, order="C")
