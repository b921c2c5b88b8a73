"""Verification of a store's chunks: every job marked done has its data on disk, readable.

A store's chunks carry a checksum (zstd frame checksums, :data:`sweep._layout.CHUNK_COMPRESSORS`) and
every chunk of a job's results is written, even one holding fill values only (stores
with the root attribute ``sweep_chunks: "complete"``). :func:`verify_store` reads every
chunk that holds a finished job's data once and finds

- chunks that are missing, truncated or fail their checksum (named in the report);
- jobs marked done whose cells hold the fill value in every variable over all space
  dimensions: ``done`` set while the data never reached the disk (a forced mask).

- jobs whose marks disagree with their error message (``failed`` without one, ``done``
  with one): their marks are re-derived from the data, as are all of them when the masks
  themselves are untrusted (``derive=True``: their manifest entry does not match).

The jobs touched by any of these lose their ``done`` (or ``failed``) mark, so that a
resume recomputes exactly them, and only them.
"""

from __future__ import annotations

import itertools
import json
import logging
import math
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.core.metadata import ArrayV3Metadata

from ._errors import StoreMismatchError
from ._layout import COMPLETE_CHUNKS
from ._store import quiet_zarr, store_array

__all__ = ["IntegrityReport", "verify_store"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class IntegrityReport:
    """What :func:`verify_store` found.

    Attributes
    ----------
    done, failed : numpy.ndarray of bool
        The store's masks over the space dimensions, without the damaged jobs.
    damaged : numpy.ndarray of bool
        Jobs marked done or failed whose results cannot be trusted (to recompute).
    bad_chunks : tuple of str
        ``"<array>/<chunk key>: <what is wrong>"`` for every bad chunk.
    unreadable : tuple of str
        ``"<array>/<chunk key>"``, the store-relative path of every chunk (or shard) file
        that exists but cannot be decoded: a resume removes them before it writes, since
        zarr cannot write into a shard whose index is damaged.
    unwritten : int
        Jobs marked done whose data cells all hold the fill value.
    corrected : int
        Jobs not damaged whose masks on disk differ from the verified ones (a failed
        job marked done, a done job marked failed or pending): to write back.
    chunks_read : int
        Chunks read and decoded.
    seconds : float
        Wall time of the verification (s).
    """

    done: np.ndarray
    failed: np.ndarray
    damaged: np.ndarray
    bad_chunks: tuple[str, ...]
    unreadable: tuple[str, ...]
    unwritten: int
    corrected: int
    chunks_read: int
    seconds: float

    @property
    def n_damaged(self) -> int:
        """Number of jobs to recompute."""
        return int(self.damaged.sum())

    @property
    def ok(self) -> bool:
        return not self.bad_chunks and not self.damaged.any() and not self.corrected

    def summary(self) -> str:
        """One line: chunks read, bad chunks, jobs to recompute."""
        head = f"{self.chunks_read} chunks verified in {self.seconds:.2f} s"
        if self.ok:
            return f"{head}: all present and readable"
        corrected = (
            f", {self.corrected} jobs whose done/failed marks disagree with their data"
            if self.corrected
            else ""
        )
        return (
            f"{head}: {len(self.bad_chunks)} bad chunks, {self.unwritten} jobs marked done "
            f"without data{corrected}; {self.n_damaged} jobs to recompute"
        )


def _grid(shape: tuple[int, ...], chunks: tuple[int, ...]) -> Iterator[tuple[int, ...]]:
    return itertools.product(*(range(math.ceil(n / c)) for n, c in zip(shape, chunks, strict=True)))


def _region(cid: tuple[int, ...], chunks: tuple[int, ...], shape: tuple[int, ...]) -> tuple:
    return tuple(
        slice(i * c, min((i + 1) * c, n)) for i, c, n in zip(cid, chunks, shape, strict=True)
    )


def _chunk_files(folder: Path) -> set[str]:
    """Keys (``c/0/1``) of the chunk files of one array, from one walk of its folder."""
    found: set[str] = set()
    top = folder / "c"
    for root, _dirs, files in os.walk(top):
        rel = Path(root).relative_to(folder).as_posix()
        found.update(f"{rel}/{f}" for f in files if not f.endswith(".partial"))
    return found


def _is_fill(values: np.ndarray, fill, own_axes: int) -> np.ndarray:
    """Per job: every cell equals the fill value (NaN fills NaN)."""
    if values.dtype.kind in "fc" and np.isnan(fill):
        same = np.isnan(values)
    else:
        same = values == fill
    return same.reshape(same.shape[: same.ndim - own_axes] + (-1,)).all(axis=-1)


#: Largest read of one array at a time (bytes): chunks are fetched a slab of chunk rows
#: per call (zarr reads and decodes those concurrently), one by one only after an error.
_SLAB_BYTES = 64 * 2**20


class _SlabReader:
    """Values of one array's storage units, read a slab of unit rows at a time."""

    def __init__(self, arr: zarr.Array, unit: tuple[int, ...], k: int) -> None:
        self.arr, self.k = arr, k
        self.rows = unit[0] if k else 1
        row_bytes = self.rows * math.prod(arr.shape[1:]) * max(arr.dtype.itemsize, 16)
        self.per_slab = max(1, _SLAB_BYTES // max(row_bytes, 1))
        self._slab: tuple[int, Any, int] | None = None

    def read(self, cid: tuple[int, ...], region: tuple[slice, ...]) -> np.ndarray:
        """The unit's values; raises if they do not decode."""
        if not self.k:
            return np.asarray(self.arr[...])
        index = cid[0] // self.per_slab
        if self._slab is None or self._slab[0] != index:
            start = index * self.per_slab * self.rows
            stop = min(start + self.per_slab * self.rows, self.arr.shape[0])
            try:
                values: Any = np.asarray(self.arr[start:stop])
            except Exception as exc:  # some unit of the slab is bad: read one by one
                values = exc
            self._slab = (index, values, start)
        _, values, start = self._slab
        if isinstance(values, Exception):
            return np.asarray(self.arr[region])
        local = (slice(region[0].start - start, region[0].stop - start), *region[1:])
        return values[local]


def _v3(arr: zarr.Array) -> ArrayV3Metadata:
    """The Zarr v3 metadata of a store's array (sweep stores are v3)."""
    meta = arr.metadata
    if not isinstance(meta, ArrayV3Metadata):
        raise StoreMismatchError(f"{arr.name!r}: not a Zarr v3 array of a sweep store")
    return meta


class _Verifier:
    def __init__(self, path: Path) -> None:
        self.path = path
        with quiet_zarr():
            self.group = zarr.open_group(str(path), mode="r")
        attrs = self.group.attrs.asdict()
        self.complete = attrs.get(COMPLETE_CHUNKS[0]) == COMPLETE_CHUNKS[1]
        done = store_array(self.group, "done")
        self.dims = tuple(_v3(done).dimension_names or ())
        self.shape = tuple(done.shape)
        self.depends = json.loads(str(attrs.get("sweep_depends_on", "{}") or "{}"))
        self.bad: list[str] = []
        self.unreadable: list[str] = []
        self.read = 0

    def _chunks(self, arr: zarr.Array, name: str, need: np.ndarray, expect: np.ndarray):
        """``(region, values or None)`` for every stored unit of ``arr`` where ``need``;
        a missing unit is damage where ``expect`` (jobs marked resolved), else just absent."""
        unit = tuple(getattr(arr, "shards", None) or arr.chunks)
        k = need.ndim
        files = _chunk_files(self.path / name)
        encode = _v3(arr).chunk_key_encoding.encode_chunk_key
        reader = _SlabReader(arr, unit, k)
        for cid in _grid(need.shape, unit[:k]):
            region = _region(cid, unit[:k], need.shape)
            if not need[region].any():
                continue
            key = encode(cid + (0,) * (arr.ndim - k))
            if key not in files:
                if self.complete:
                    if expect[region].any():
                        self.bad.append(f"{name}/{key}: missing")
                    yield region, None
                else:
                    yield (
                        region,
                        np.full(
                            tuple(s.stop - s.start for s in region) + arr.shape[k:], arr.fill_value
                        ),
                    )
                continue
            try:
                values = reader.read(cid, region)
            except Exception as exc:  # truncated, checksum mismatch, undecodable
                self.bad.append(f"{name}/{key}: unreadable ({type(exc).__name__}: {exc})")
                self.unreadable.append(f"{name}/{key}")
                yield region, None
                continue
            self.read += 1
            yield region, values

    def _mask(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """A mask over the space, and the jobs of its unreadable chunks."""
        arr = store_array(self.group, name)
        out = np.zeros(self.shape, dtype=bool)
        lost = np.zeros(self.shape, dtype=bool)
        files = _chunk_files(self.path / name)
        encode = _v3(arr).chunk_key_encoding.encode_chunk_key
        unit = tuple(getattr(arr, "shards", None) or arr.chunks)
        reader = _SlabReader(arr, unit, len(self.shape))
        for cid in _grid(self.shape, unit):
            if encode(cid) not in files:
                continue  # nothing resolved there (or the mask is lost: all pending)
            region = _region(cid, unit, self.shape)
            try:
                out[region] = np.asarray(reader.read(cid, region), dtype=bool)
                self.read += 1
            except Exception as exc:
                self.bad.append(f"{name}/{encode(cid)}: unreadable ({type(exc).__name__}: {exc})")
                self.unreadable.append(f"{name}/{encode(cid)}")
                lost[region] = True
        return out, lost

    def _messages(self, need: np.ndarray, expect: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per job: a non-empty error message, and whether its message is unknown."""
        message = np.zeros(self.shape, dtype=bool)
        unknown = np.zeros(self.shape, dtype=bool)
        arr = store_array(self.group, "error")
        for region, values in self._chunks(arr, "error", need, expect):
            if values is None:
                unknown[region] = True
            else:
                message[region] = np.asarray(values) != ""
        return message, unknown

    def _data(self, done: np.ndarray, expect: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per job: a chunk of its results is missing or unreadable, and every cell of its
        results over all space dims holds the fill value."""
        lost = np.zeros(self.shape, dtype=bool)
        all_fill = done.copy()
        for name, space_dims in self.depends.items():
            axes = tuple(self.dims.index(d) for d in space_dims)
            others = tuple(a for a in range(len(self.dims)) if a not in axes)
            need = done.any(axis=others) if others else done
            hope = expect.any(axis=others) if others else expect
            arr = store_array(self.group, name)
            full = len(axes) == len(self.dims)
            for region, values in self._chunks(arr, name, np.asarray(need), np.asarray(hope)):
                spots = [slice(None)] * len(self.dims)
                for a, r in zip(axes, region, strict=True):
                    spots[a] = r
                where = tuple(spots)
                if values is None:
                    lost[where] |= done[where]
                elif full:
                    all_fill[where] &= _is_fill(values, arr.fill_value, arr.ndim - len(axes))
        if not any(len(d) == len(self.dims) for d in self.depends.values()):
            all_fill[...] = False  # no variable over every dimension: nothing to tell by
        return lost, all_fill

    def run(self, derive: bool) -> dict[str, Any]:
        """The verified masks; ``derive``: from the data alone (the masks are untrusted).

        A job is failed if its error message is not empty, done if its message is empty
        and its results are on disk and not all fill values; jobs whose masks disagree
        with their message, or whose mask chunk is lost, are re-derived so.
        """
        stored_done, lost_done = self._mask("done")
        stored_failed, lost_failed = self._mask("failed")
        marked = stored_done | stored_failed
        rederive = np.full(self.shape, derive) | lost_done | lost_failed
        message, unknown = self._messages(marked | rederive, marked & ~rederive)
        inconsistent = ~rederive & ~unknown & ((stored_failed & ~message) | (stored_done & message))
        rederive |= inconsistent
        done = np.where(rederive, ~message, stored_done) & ~unknown
        failed = np.where(rederive, message, stored_failed) & ~unknown & ~done
        lost, all_fill = self._data(done | stored_done, stored_done & ~rederive)
        unwritten = int((stored_done & all_fill & ~lost).sum())
        done &= ~lost & ~all_fill
        damaged = (stored_done & ~done) | (stored_failed & ~failed & ~done)
        changed = (done != stored_done) | (failed != stored_failed)
        return {
            "done": done,
            "failed": failed,
            "damaged": damaged,
            "unwritten": unwritten,
            "corrected": int((changed & ~damaged).sum()),
        }


def verify_store(
    store: str | os.PathLike[str], *, derive: bool = False, log: bool = True
) -> IntegrityReport:
    """Check that every job marked done (or failed) in a store has readable results.

    Reads each chunk holding a resolved job's data once (so its checksum is verified)
    and checks that the chunks of done jobs exist and that their data is not all fill,
    and that the masks agree with the error messages (a failed job has one, a done job
    none); jobs whose masks disagree are judged by their data, as with ``derive``.

    Parameters
    ----------
    store : path
        A store written by :func:`sweep.run_sweep`.
    derive : bool, optional
        Ignore the ``done``/``failed`` masks (they are untrusted: their manifest entry
        does not match) and derive them from the data: a job is failed if its message
        is not empty, done if its results are on disk, readable and not all fill.
    log : bool, optional
        Log the finding (a warning naming the bad chunks, if any).

    Returns
    -------
    IntegrityReport
        The masks without the damaged jobs, the bad chunks and the damaged jobs.
    """
    start = time.perf_counter()
    v = _Verifier(Path(os.fspath(store)))
    found = v.run(derive)
    report = IntegrityReport(
        **found,
        bad_chunks=tuple(v.bad),
        unreadable=tuple(v.unreadable),
        chunks_read=v.read,
        seconds=time.perf_counter() - start,
    )
    if not log:
        return report
    (logger.info if report.ok else logger.warning)("store %s: %s", store, report.summary())
    for line in report.bad_chunks[:20]:
        logger.warning("store %s: %s", store, line)
    return report
