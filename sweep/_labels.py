"""Selecting an axis by its labels or by a short name: the index :func:`open_store` sets.

An axis of string labels may carry non-dimension coordinates along it that name its
entries more briefly (``Axis(coords=...)``, e.g. a profile name beside the label
``"homogeneous(m=1.0,d=0.5)"``). :class:`LabelIndex` is a :class:`xarray.indexes.PandasIndex`
that also accepts such a name where it names exactly one entry, so that
``ds.sel(inertia="homogeneous")`` selects what ``ds.sel(inertia="homogeneous(m=1.0,d=0.5)")``
does. A label always wins over a name; a name shared by several entries is refused with
their labels.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from typing import Any

import numpy as np
import xarray as xr
from xarray.indexes import PandasIndex

from ._space import RESERVED_NAMES

__all__ = ["LabelIndex", "with_label_indexes"]


class LabelIndex(PandasIndex):
    """A :class:`~xarray.indexes.PandasIndex` of string labels that also selects by name.

    Parameters
    ----------
    array, dim, coord_dtype
        As for :class:`~xarray.indexes.PandasIndex`.
    names : mapping of str to tuple of str, optional
        The other names of each label (one per naming coordinate).

    Examples
    --------
    >>> ds = xr.Dataset(
    ...     {"x": ("p", [1.0, 2.0, 3.0])},
    ...     coords={"p": ["a(k=1)", "a(k=2)", "b(k=1)"], "kind": ("p", ["a", "a", "b"])},
    ... )
    >>> ds = with_label_indexes(ds)
    >>> float(ds.x.sel(p="b")), float(ds.x.sel(p="a(k=2)"))
    (3.0, 2.0)
    >>> ds.x.sel(p="a")
    Traceback (most recent call last):
    ...
    KeyError: "'a' names 2 entries of p ('a(k=1)', 'a(k=2)'): select one by its label"
    """

    __slots__ = ("names",)

    def __init__(
        self,
        array: Any,
        dim: Hashable,
        coord_dtype: Any = None,
        *,
        fastpath: bool = False,
        names: Mapping[str, tuple[str, ...]] | None = None,
    ) -> None:
        super().__init__(array, dim, coord_dtype, fastpath=fastpath)
        self.names = dict(names or {})

    @classmethod
    def from_variables(cls, variables, *, options):
        options = dict(options)
        names = options.pop("names", None)
        plain = PandasIndex.from_variables(variables, options=options)
        return cls(plain.index, plain.dim, plain.coord_dtype, fastpath=True, names=names)

    def _replace(self, index, dim=None, coord_dtype=None):
        out = super()._replace(index, dim, coord_dtype)
        out.names = {k: v for k, v in self.names.items() if k in set(index)}
        return out

    def _label(self, value: Any, dim: Hashable) -> Any:
        """The label ``value`` is, or the one label it names."""
        if not isinstance(value, str) or value in self.index:
            return value
        present = set(self.index)
        found = [k for k, names in self.names.items() if k in present and value in names]
        if len(found) > 1:
            listed = ", ".join(repr(k) for k in found)
            raise KeyError(
                f"{value!r} names {len(found)} entries of {dim} ({listed}): select one by its label"
            )
        return found[0] if found else value

    def sel(self, labels: dict[Any, Any], method=None, tolerance=None):
        (coord, label), dim = next(iter(labels.items())), self.dim
        if isinstance(label, str | np.str_):
            label = self._label(str(label), dim)
        elif isinstance(label, list | tuple) or (
            isinstance(label, np.ndarray) and label.dtype.kind in "UOT"
        ):
            label = [self._label(str(v), dim) if isinstance(v, str) else v for v in label]
        return super().sel({coord: label}, method=method, tolerance=tolerance)


def _naming_coords(ds: xr.Dataset, dim: Hashable) -> list[Hashable]:
    """The string coordinates along ``dim`` alone, besides its own and the engine's
    (``error``: the jobs' messages, along the only axis of a one-axis sweep)."""
    return [
        name
        for name, coord in ds.coords.items()
        if name != dim
        and name not in RESERVED_NAMES
        and coord.dims == (dim,)
        and coord.dtype.kind in "UOT"
    ]


def with_label_indexes(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with a :class:`LabelIndex` on each string axis that has naming coordinates.

    The naming coordinates are the 1-D string coordinates along that axis alone (they are
    read: axes are short). Other indexes, and the data, are left as they are.
    """
    for dim in map(str, ds.dims):
        index = ds.xindexes.get(dim)
        coords = _naming_coords(ds, dim)
        if type(index) is not PandasIndex or ds[dim].dtype.kind not in "UO" or not coords:
            continue
        columns = [[str(v) for v in ds[c].values.tolist()] for c in coords]
        labels = [str(v) for v in ds[dim].values.tolist()]
        names = {
            label: tuple(col[i] for col in columns if col[i]) for i, label in enumerate(labels)
        }
        ds = ds.drop_indexes(dim).set_xindex(dim, LabelIndex, names=names)
    return ds
