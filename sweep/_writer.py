"""Buffered writing of job results into the store, whole chunks at a time.

Results are kept in memory, one buffer per open chunk, and written as whole
chunks (no read-modify-write) on :meth:`StoreWriter.flush`. Each flush writes
every dirty data chunk first and the ``failed``/``done`` masks last, so a
client killed at any moment leaves a store in which every job marked done has
its data on disk. zarr's local store writes each chunk file atomically
(temporary file, then rename), so no chunk is ever half-written.
"""

from __future__ import annotations

import logging
import re
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import version

import numpy as np
import zarr

from ._layout import ResultSchema, VariableSpec
from ._store import store_array

__all__ = ["StoreWriter"]

logger = logging.getLogger(__name__)

_STRING = np.dtypes.StringDType()
_MAX_CLEAN_SUBSET_BUFFERS = 256
#: zarr writes local chunks atomically (temporary file + rename) from this version on
_ATOMIC_ZARR = (3, 1, 3)


def _check_zarr_writes_atomically() -> None:
    found = tuple(int(x) for x in re.findall(r"\d+", version("zarr"))[:3])
    if found < _ATOMIC_ZARR:
        logger.warning(
            "zarr %s writes chunks non-atomically: a client killed mid-write may "
            "leave a corrupt chunk; upgrade to zarr >= 3.1.3",
            version("zarr"),
        )


@dataclass
class _Buffer:
    region: tuple[slice, ...]
    arrays: dict[str, np.ndarray]
    dirty: bool = False


@dataclass(kw_only=True)
class _MainBuffer(_Buffer):
    """A chunk of the space: the variables over every space dimension and the errors."""

    error: np.ndarray
    expected: int = 0
    resolved: int = 0

    @property
    def complete(self) -> bool:
        return self.resolved >= self.expected


@dataclass(kw_only=True)
class _SubsetBuffer(_Buffer):
    """A chunk of the variables over fewer space dimensions, and which entries are set."""

    filled: np.ndarray = field(repr=False)


def _region(
    cid: tuple[int, ...], chunks: tuple[int, ...], shape: tuple[int, ...]
) -> tuple[slice, ...]:
    return tuple(
        slice(c * k, min((c + 1) * k, n)) for c, k, n in zip(cid, chunks, shape, strict=True)
    )


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


class StoreWriter:
    """Collects job results and writes them to the store chunk by chunk.

    Parameters
    ----------
    group : zarr.Group
        Root group of the store, open for writing.
    space_dims, space_shape, chunks : tuple
        Space dimensions, their lengths and the chunk shape along them.
    schema : ResultSchema
        The result variables.
    masks : (done, failed), optional
        The store's masks as verified (:func:`sweep._integrity.verify_store`): jobs
        not marked done here are run again and their chunks rewritten from scratch;
        default: read from the store.
    on_flush : callable, optional
        Called after each flush, once the masks are written (the driver records their
        checksums in the store's manifest).

    Attributes
    ----------
    done, failed : numpy.ndarray of bool
        In-memory copies of the store's masks, over the space dimensions; read
        from the store at start and kept current (ahead of the store until the
        next flush).
    n_done, n_failed : int
        Their counts.
    """

    def __init__(
        self,
        group: zarr.Group,
        space_dims: tuple[str, ...],
        space_shape: tuple[int, ...],
        chunks: tuple[int, ...],
        schema: ResultSchema,
        masks: tuple[np.ndarray, np.ndarray] | None = None,
        on_flush: Callable[[], None] | None = None,
    ) -> None:
        _check_zarr_writes_atomically()
        self._group = group
        self._on_flush = on_flush
        self._dims, self._shape, self._chunks = space_dims, space_shape, chunks
        # every chunk is written, all-fill ones too: a missing chunk is damage (_integrity)
        self._arrays = {
            name: store_array(group, name).with_config({"write_empty_chunks": True})
            for name in (*schema.names, "done", "failed", "error")
        }
        done, failed = (
            masks if masks is not None else (self._arrays["done"][...], self._arrays["failed"][...])
        )
        self.done = np.array(done, dtype=bool).reshape(space_shape)
        self.failed = np.array(failed, dtype=bool).reshape(space_shape)
        self.n_done, self.n_failed = int(self.done.sum()), int(self.failed.sum())
        self._full = [v for v in schema.variables if v.space_dims == space_dims]
        subsets: dict[tuple[str, ...], list[VariableSpec]] = {}
        for v in schema.variables:
            if v.space_dims != space_dims:
                subsets.setdefault(v.space_dims, []).append(v)
        self._subsets = subsets
        self._axis = {d: i for i, d in enumerate(space_dims)}
        self._main: dict[tuple[int, ...], _MainBuffer] = {}
        self._sub: OrderedDict[tuple, _SubsetBuffer] = OrderedDict()
        self.flush_seconds = 0.0
        self.n_flushes = 0

    # -- buffers ---------------------------------------------------------------------------
    def _open_main(self, cid: tuple[int, ...]) -> _MainBuffer:
        region = _region(cid, self._chunks, self._shape)
        shape = tuple(s.stop - s.start for s in region)
        load = bool(self.done[region].any())
        arrays = {
            v.name: (
                np.asarray(self._arrays[v.name][region])
                if load
                else np.full(shape + v.shape, v.fill, dtype=v.dtype)
            )
            for v in self._full
        }
        error = (
            np.asarray(self._arrays["error"][region], dtype=_STRING)
            if self.failed[region].any()
            else np.full(shape, "", dtype=_STRING)
        )
        buf = _MainBuffer(
            region=region, arrays=arrays, error=error, expected=int((~self.done[region]).sum())
        )
        self._main[cid] = buf
        return buf

    def _subset_buffer(
        self, dims: tuple[str, ...], index: tuple[int, ...]
    ) -> tuple[_SubsetBuffer, tuple]:
        axes = [self._axis[d] for d in dims]
        chunks = tuple(self._chunks[a] for a in axes)
        shape = tuple(self._shape[a] for a in axes)
        sub_index = tuple(index[a] for a in axes)
        cid = tuple(i // c for i, c in zip(sub_index, chunks, strict=True))
        key = (dims, cid)
        buf = self._sub.get(key)
        if buf is None:
            region = _region(cid, chunks, shape)
            full_region = [slice(None)] * len(self._shape)
            for a, r in zip(axes, region, strict=True):
                full_region[a] = r
            others = tuple(a for a in range(len(self._shape)) if a not in axes)
            filled = np.asarray(self.done[tuple(full_region)].any(axis=others))  # 0-d for no dims
            sizes = tuple(r.stop - r.start for r in region)
            arrays = {
                v.name: (
                    np.asarray(self._arrays[v.name][region])
                    if filled.any()
                    else np.full(sizes + v.shape, v.fill, dtype=v.dtype)
                )
                for v in self._subsets[dims]
            }
            buf = _SubsetBuffer(region=region, arrays=arrays, filled=filled)
            self._sub[key] = buf
        self._sub.move_to_end(key)
        local = tuple(i - r.start for i, r in zip(sub_index, buf.region, strict=True))
        return buf, local

    # -- recording -------------------------------------------------------------------------
    def record(
        self,
        index: tuple[int, ...],
        arrays: Mapping[str, np.ndarray] | None,
        error: str | None = None,
    ) -> str | None:
        """Record one job's outcome: its arrays, or (``arrays=None``) its error message;
        both for a failed job's partial results (written, and the job marked failed).

        Returns
        -------
        str or None
            The error recorded for the job: ``error``, or a message if the
            job's value of a variable declared to depend on fewer space
            dimensions differs (bitwise) from another job's; None on success.
        """
        cid = tuple(i // c for i, c in zip(index, self._chunks, strict=True))
        buf = self._main.get(cid) or self._open_main(cid)
        local = tuple(i - r.start for i, r in zip(index, buf.region, strict=True))
        subs = []
        if arrays is not None:
            for dims, specs in self._subsets.items():
                sub, sub_local = self._subset_buffer(dims, index)
                subs.append((sub, sub_local, specs))
                if sub.filled[sub_local]:
                    for v in specs:
                        if not _same_bits(sub.arrays[v.name][sub_local], arrays[v.name]):
                            error = (
                                f"TemplateError: variable {v.name!r} depends only on "
                                f"{list(dims)} but differs between jobs at the same "
                                f"position along those dimensions"
                            )
                            arrays = None
                            break
                if arrays is None:
                    break
        if arrays is not None:
            for v in self._full:
                buf.arrays[v.name][local] = arrays[v.name]
            for sub, sub_local, specs in subs:
                for v in specs:
                    sub.arrays[v.name][sub_local] = arrays[v.name]
                sub.filled[sub_local] = True
                sub.dirty = True
            buf.error[local] = error or ""
        else:
            for v in self._full:
                buf.arrays[v.name][local] = v.fill
            buf.error[local] = error or "unknown error"
        ok = arrays is not None and error is None
        self.n_done += int(ok) - int(self.done[index])
        self.n_failed += int(not ok) - int(self.failed[index])
        self.done[index] = ok
        self.failed[index] = not ok
        buf.resolved += 1
        buf.dirty = True
        return None if ok else str(buf.error[local])

    @property
    def has_complete_chunks(self) -> bool:
        """Whether some chunk has all its jobs resolved and awaits writing."""
        return any(b.dirty and b.complete for b in self._main.values())

    @property
    def dirty(self) -> bool:
        """Whether some result is not yet written."""
        return any(b.dirty for b in self._main.values()) or any(b.dirty for b in self._sub.values())

    # -- writing ---------------------------------------------------------------------------
    def flush(self) -> None:
        """Write every dirty chunk: data first, then the ``failed`` and ``done`` masks."""
        start = time.perf_counter()
        main = [b for b in self._main.values() if b.dirty]
        subs = [b for b in self._sub.values() if b.dirty]
        if not main and not subs:
            return
        for buf in main:
            for name, values in buf.arrays.items():
                self._arrays[name][buf.region] = values
            self._arrays["error"][buf.region] = buf.error
        for sub in subs:
            for name, values in sub.arrays.items():
                self._arrays[name][sub.region] = values
        for buf in main:
            self._arrays["failed"][buf.region] = self.failed[buf.region]
            self._arrays["done"][buf.region] = self.done[buf.region]
        if self._on_flush is not None:
            self._on_flush()
        for written in (*main, *subs):
            written.dirty = False
        for cid in [c for c, b in self._main.items() if b.complete]:
            del self._main[cid]
        while len(self._sub) > _MAX_CLEAN_SUBSET_BUFFERS:
            key = next((k for k, b in self._sub.items() if not b.dirty), None)
            if key is None:
                break
            del self._sub[key]
        elapsed = time.perf_counter() - start
        self.flush_seconds += elapsed
        self.n_flushes += 1
        logger.debug("flushed %d chunks in %.3f s", len(main) + len(subs), elapsed)

    def open_chunks(self) -> int:
        """Number of chunks currently held in memory."""
        return len(self._main) + len(self._sub)
