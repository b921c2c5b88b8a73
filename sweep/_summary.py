"""Reading stores back: open one as a dataset, summarise what it holds."""

from __future__ import annotations

import json
import os
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ._check import check_store
from ._integrity import IntegrityReport
from ._labels import with_label_indexes
from ._store import ERROR, quiet_zarr, read_runs

__all__ = ["AxisSummary", "StoreSummary", "open_store", "summarize_store"]

_MAX_ERRORS = 10


def open_store(store: str | os.PathLike[str], **kwargs: Any) -> xr.Dataset:
    """Open a sweep store lazily (``xarray.open_zarr`` with consolidated metadata).

    Plain ``xarray.open_zarr(path)`` works as well. This also silences zarr's warning
    about consolidated v3 metadata, reads ``error`` as a coordinate in stores written
    before it was one (so that ``ds.where(ds.done)`` masks the numbers and leaves the
    messages be), reads the masks ``done`` and ``failed`` into memory (one byte a job:
    ``ds.where(ds.done, drop=True)`` needs them computed), and indexes each axis of string labels with a
    :class:`~sweep._labels.LabelIndex`: the axis then also selects by the value of a
    string coordinate along it where that value names one entry (a profile name:
    ``ds.sel(inertia="homogeneous")``).

    Examples
    --------
    >>> ds = open_store("quickstart.zarr")  # doctest: +SKIP
    >>> ds.where(ds.done).sel(inertia="realistic", tau0=5.0).skewness  # doctest: +SKIP
    """
    kwargs.setdefault("consolidated", True)
    with quiet_zarr():
        ds = xr.open_zarr(os.fspath(store), **kwargs)
    if ERROR in ds.data_vars:
        ds = ds.set_coords(ERROR)
    for mask in ("done", "failed"):  # one byte a job; lazy, `where(ds.done, drop=True)` fails
        if mask in ds.data_vars:
            ds[mask] = ds[mask].load()
    return with_label_indexes(ds)


def _builtin(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


@dataclass(frozen=True)
class AxisSummary:
    """One sweep dimension of a store."""

    name: str
    size: int
    values: tuple[Any, ...]
    units: str | None
    long_name: str | None

    def __str__(self) -> str:
        shown = ", ".join(map(str, self.values[:8])) + (", ..." if self.size > 8 else "")
        units = f" [{self.units}]" if self.units else ""
        long_name = (
            f"  ({self.long_name})" if self.long_name and self.long_name != self.name else ""
        )
        return f"{self.name} ({self.size}){units}: {shown}{long_name}"


@dataclass(frozen=True)
class StoreSummary:
    """What a store holds: axes, variables, progress, failures, attributes, runs."""

    path: Path
    axes: tuple[AxisSummary, ...]
    variables: dict[str, tuple[str, ...]]
    total: int
    done: int
    failed: int
    created: str | None
    fingerprint: str | None
    attrs: dict[str, Any] = field(repr=False)
    errors: tuple[tuple[dict[str, Any], str], ...] = ()
    runs: tuple[dict[str, Any], ...] = field(default=(), repr=False)
    integrity: IntegrityReport | None = field(default=None, repr=False)
    damage: tuple[str, ...] = ()

    @property
    def pending(self) -> int:
        """Jobs neither done nor failed."""
        return self.total - self.done - self.failed

    def _integrity_lines(self) -> list[str]:
        lines = []
        chunks: set[str] = set()
        if self.integrity is not None:
            lines.append(f"integrity: {self.integrity.summary()}")
            shown = self.integrity.bad_chunks[:_MAX_ERRORS]
            lines += [f"  corrupt chunk {line}" for line in shown]
            if len(self.integrity.bad_chunks) > len(shown):
                lines.append(f"  ... and {len(self.integrity.bad_chunks) - len(shown)} more")
            chunks = set(self.integrity.bad_chunks)
        elif self.damage:
            lines.append("integrity: data chunks not verified")
        damage = [d for d in self.damage if d not in chunks]
        lines += [f"  damaged {line}" for line in damage[:_MAX_ERRORS]]
        if len(damage) > _MAX_ERRORS:
            lines.append(f"  ... and {len(damage) - _MAX_ERRORS} more")
        if damage or (self.integrity is not None and not self.integrity.ok):
            lines.append(
                "  (a resume, e.g. `gridnoise run` again, repairs the metadata and "
                "recomputes those jobs)"
            )
        return lines

    def __str__(self) -> str:
        return self.format()

    def format(self, *, variables: bool = True, attrs: Sequence[str] | None = None) -> str:
        """The report: ``str()`` of the summary is ``format()``, everything.

        Parameters
        ----------
        variables : bool
            List the data variables with their dimensions.
        attrs : sequence of str, optional
            The dataset attributes to list, in this order (those the store has); default
            all of them.
        """
        lines = [
            f"store: {self.path}",
            f"created: {self.created}   fingerprint: {self.fingerprint}",
            f"jobs: {self.total} total, {self.done} done, {self.failed} failed, "
            f"{self.pending} pending",
            "axes:",
        ]
        lines += [f"  {a}" for a in self.axes]
        if variables:
            lines.append("variables:")
            lines += [f"  {name} ({', '.join(dims)})" for name, dims in self.variables.items()]
        lines += self._integrity_lines()
        if self.errors:
            lines.append(f"failures (first {len(self.errors)} of {self.failed}):")
            for labels, message in self.errors:
                where = ", ".join(f"{k}={v}" for k, v in labels.items())
                lines.append(f"  {where}: {message}")
        if self.runs:
            last = self.runs[-1]
            lines.append(
                f"runs: {len(self.runs)}; last {last.get('status')} at "
                f"{last.get('finished') or last.get('started')}, "
                f"{last.get('computed', 0)} jobs computed in "
                f"{last.get('wall_seconds', 0):.1f} s on "
                f"{len(last.get('workers', {}))} workers"
            )
        listed = (
            self.attrs if attrs is None else {k: self.attrs[k] for k in attrs if k in self.attrs}
        )
        if listed:
            lines.append("attrs:")
            for key, value in listed.items():
                text = value if isinstance(value, str) else json.dumps(value)
                if "\n" in text.strip():
                    lines.append(f"  {key}: |")
                    lines.append(textwrap.indent(text.rstrip("\n"), "    "))
                else:
                    lines.append(f"  {key}: {text}")
        return "\n".join(lines)


def summarize_store(store: str | os.PathLike[str]) -> StoreSummary:
    """Summarise a sweep store (for ``gridnoise show``); ``str()`` of it is a report.

    Parameters
    ----------
    store : path
        A store written by :func:`sweep.run_sweep`.

    Every chunk holding a finished job's data is read once and its checksum verified,
    and the metadata, coordinates and masks are checked against the store's manifest
    (:func:`sweep.check_store`); the summary names what is damaged.

    Returns
    -------
    StoreSummary
    """
    ds = open_store(store)
    check = check_store(store)
    integrity = check.integrity
    if integrity is None:  # its chunks could not be verified: the damage says why
        done, failed = np.asarray(ds["done"].values), np.asarray(ds["failed"].values)
    else:
        done, failed = integrity.done, integrity.failed  # damaged jobs count as pending
    dims = tuple(map(str, ds["done"].dims))
    axes = tuple(
        AxisSummary(
            name=d,
            size=ds.sizes[d],
            values=tuple(ds[d].values.tolist()),
            units=ds[d].attrs.get("units"),
            long_name=ds[d].attrs.get("long_name"),
        )
        for d in dims
    )
    errors = []
    if failed.any():
        for index in np.argwhere(failed)[:_MAX_ERRORS]:
            labels = {d: _builtin(ds[d].values[i]) for d, i in zip(dims, index, strict=True)}
            message = ds["error"][tuple(int(i) for i in index)].values  # reads one chunk
            errors.append((labels, str(message)))
    user = {k: v for k, v in ds.attrs.items() if not k.startswith("sweep_")}
    return StoreSummary(
        path=Path(os.fspath(store)).absolute(),
        axes=axes,
        variables={str(k): tuple(map(str, v.dims)) for k, v in ds.data_vars.items()},
        total=int(done.size),
        done=int(done.sum()),
        failed=int(failed.sum()),
        created=ds.attrs.get("sweep_created"),
        fingerprint=ds.attrs.get("sweep_fingerprint"),
        attrs=user,
        errors=tuple(errors),
        runs=tuple(read_runs(Path(os.fspath(store)))),
        integrity=integrity,
        damage=check.problems,
    )
