"""A figure as data: the drawing function of :mod:`gridnoise.figures` and its arguments.

A :class:`FigureRecipe` is what ``gridnoise report`` calls to draw one figure — a public
function of :mod:`gridnoise.figures` and the datasets and values it is given — held so
that the figure can be drawn again without the store, by the code of the day.
:meth:`FigureRecipe.encode` writes it as text (base64 of a compressed ``.npz`` file: the
arrays exactly, a JSON manifest for the rest; no pickle), :meth:`FigureRecipe.decode`
reads it back, and :meth:`FigureRecipe.trimmed` drops the dataset variables the figure
does not draw, so that the text stays small. ``python -m gridnoise.docs`` stores the
recipe of each figure of ``docs/figures/`` in the PNG file beside the digest of what it
drew (:func:`gridnoise.figures.figure_digest`); its ``--check`` draws the recipe again and
compares the digests, so a figure drawn in another style, or from other data, is stale.

Figures are drawn in :func:`drawing_style`: matplotlib's defaults with
:data:`gridnoise.figures.FIGURE_STYLE` on top, whatever the user's ``matplotlibrc``.
"""

from __future__ import annotations

import base64
import io
import json
import logging
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

__all__ = ["FigureRecipe", "drawing_style"]

log = logging.getLogger(__name__)


@contextmanager
def drawing_style() -> Iterator[None]:
    """matplotlib's default settings with :data:`~gridnoise.figures.FIGURE_STYLE` on top."""
    import matplotlib as mpl

    from gridnoise.figures import FIGURE_STYLE

    with mpl.rc_context():
        mpl.rcdefaults()
        mpl.rcParams.update(FIGURE_STYLE)
        yield


@dataclass(frozen=True)
class FigureRecipe:
    """A public function of :mod:`gridnoise.figures` and the arguments it draws from.

    Attributes
    ----------
    function : str
        Its name in ``gridnoise.figures.__all__``.
    args : tuple
        Positional arguments: datasets, data arrays, dicts, numbers, strings.
    kwargs : dict
        Keyword arguments, of the same kinds.
    """

    function: str
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)

    @classmethod
    def of(cls, thunk: Callable[[], Figure | None]) -> FigureRecipe:
        """The recipe of ``functools.partial(f, *args, **kwargs)``, ``f`` public here.

        Raises
        ------
        TypeError
            For another callable (a lambda cannot be drawn again from data).
        """
        import gridnoise.figures as figures

        func = getattr(thunk, "func", None)
        name = getattr(func, "__name__", "")
        if not isinstance(thunk, partial) or getattr(figures, name, None) is not func:
            raise TypeError(f"not a partial of a gridnoise.figures function: {thunk!r}")
        return cls(name, tuple(thunk.args), dict(thunk.keywords))

    def draw(self) -> Figure | None:
        """The figure, drawn by today's :mod:`gridnoise.figures` (call in :func:`drawing_style`)."""
        import gridnoise.figures as figures

        if self.function not in figures.__all__:
            raise ValueError(f"no figure function {self.function!r} in gridnoise.figures")
        return getattr(figures, self.function)(*self.args, **self.kwargs)

    def digest(self) -> str | None:
        """:func:`~gridnoise.figures.figure_digest` of :meth:`draw` in :func:`drawing_style`
        (None where the function draws nothing)."""
        from gridnoise.figures import figure_digest

        with drawing_style():
            fig = self.draw()
            return None if fig is None else figure_digest(fig)

    def loaded(self) -> FigureRecipe:
        """The same recipe with every dataset and data array in memory."""
        return self._map(lambda x: x.load() if isinstance(x, (xr.Dataset, xr.DataArray)) else x)

    def trimmed(self, digest: str | None = None) -> FigureRecipe:
        """The recipe without the dataset variables that do not change what is drawn.

        Variables are dropped in groups, halving a group that changes the digest (or makes
        the drawing fail) until single variables are kept, so a figure reading ``k`` of
        ``n`` variables is drawn about ``2 k log2 n`` times.

        Parameters
        ----------
        digest : str, optional
            The digest to keep (default: this recipe's).
        """
        recipe = self.loaded()
        digest = recipe.digest() if digest is None else digest
        for pos in [k for k, a in enumerate(recipe.args) if isinstance(a, xr.Dataset)]:
            names = sorted(recipe.args[pos].data_vars, key=lambda n: -recipe.args[pos][n].nbytes)
            recipe = recipe._drop(pos, [str(n) for n in names], digest)
        return recipe

    def _drop(self, pos: int, names: list[str], digest: str) -> FigureRecipe:
        if not names:
            return self
        args = list(self.args)
        args[pos] = args[pos].drop_vars(names)
        candidate = replace(self, args=tuple(args))
        try:
            same = candidate.digest() == digest
        except Exception:  # a variable the figure needs: keep the group, split it
            same = False
        if same:
            return candidate
        if len(names) == 1:
            return self
        half = len(names) // 2
        return self._drop(pos, names[:half], digest)._drop(pos, names[half:], digest)

    def _map(self, fn: Callable[[Any], Any]) -> FigureRecipe:
        return replace(
            self,
            args=tuple(fn(a) for a in self.args),
            kwargs={k: fn(v) for k, v in self.kwargs.items()},
        )

    def encode(self) -> str:
        """The recipe as ASCII text: base64 of an ``.npz`` file (arrays and a manifest)."""
        arrays: dict[str, np.ndarray] = {}
        manifest = {
            "function": self.function,
            "args": [_pack(a, arrays) for a in self.args],
            "kwargs": {k: _pack(v, arrays) for k, v in self.kwargs.items()},
        }
        arrays["manifest"] = np.frombuffer(json.dumps(manifest).encode("utf-8"), dtype=np.uint8)
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        return base64.b64encode(buf.getvalue()).decode("ascii")

    @classmethod
    def decode(cls, text: str) -> FigureRecipe:
        """The recipe :meth:`encode` wrote.

        Raises
        ------
        ValueError
            For text that is not such a recipe.
        """
        try:
            with np.load(io.BytesIO(base64.b64decode(text)), allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
            manifest = json.loads(arrays.pop("manifest").tobytes().decode("utf-8"))
            return cls(
                manifest["function"],
                tuple(_unpack(a, arrays) for a in manifest["args"]),
                {k: _unpack(v, arrays) for k, v in manifest["kwargs"].items()},
            )
        except (ValueError, KeyError, TypeError, OSError) as err:
            raise ValueError(f"not a figure recipe: {type(err).__name__}: {err}") from err


def _array(value, arrays: dict[str, np.ndarray]) -> str:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biufcUSMm":  # object or variable-width strings: fixed width
        if not all(isinstance(v, str) for v in arr.ravel()):
            raise TypeError(f"an array of {arr.dtype} that is not all strings cannot be stored")
        arr = arr.astype(str)
    key = f"a{len(arrays)}"
    arrays[key] = arr
    return key


def _variable(var: xr.Variable, arrays) -> dict:
    return {"dims": list(var.dims), "data": _array(var.values, arrays), "attrs": _attrs(var.attrs)}


def _pack(value, arrays: dict[str, np.ndarray]) -> dict:
    """A JSON-able description of ``value``, its arrays added to ``arrays``."""
    if isinstance(value, xr.Dataset):
        return {
            "type": "dataset",
            "coords": {str(k): _variable(v.variable, arrays) for k, v in value.coords.items()},
            "data_vars": {str(k): _variable(v.variable, arrays) for k, v in value.items()},
            "attrs": _attrs(value.attrs),
        }
    if isinstance(value, xr.DataArray):
        return {
            "type": "dataarray",
            "name": value.name,
            "dataset": _pack(value.to_dataset(name="__x__"), arrays),
        }
    if isinstance(value, dict):
        return {"type": "dict", "items": [[k, _pack(v, arrays)] for k, v in value.items()]}
    if isinstance(value, (list, tuple)):
        return {"type": type(value).__name__, "items": [_pack(v, arrays) for v in value]}
    if isinstance(value, (np.ndarray, np.generic)):
        return {"type": "array", "data": _array(value, arrays), "scalar": np.ndim(value) == 0}
    if value is None or isinstance(value, (bool, int, float, str)):
        return {"type": "json", "value": value}
    raise TypeError(f"cannot store a {type(value).__name__} in a figure recipe")


def _unpack(spec: dict, arrays: dict[str, np.ndarray]):
    kind = spec["type"]
    if kind == "dataset":
        coords = {k: _unvariable(v, arrays) for k, v in spec["coords"].items()}
        data = {k: _unvariable(v, arrays) for k, v in spec["data_vars"].items()}
        return xr.Dataset(data, coords=coords, attrs=spec["attrs"])
    if kind == "dataarray":
        da = _unpack(spec["dataset"], arrays)["__x__"]
        return da.rename(spec["name"])
    if kind == "dict":
        return {k: _unpack(v, arrays) for k, v in spec["items"]}
    if kind in ("list", "tuple"):
        items = [_unpack(v, arrays) for v in spec["items"]]
        return items if kind == "list" else tuple(items)
    if kind == "array":
        arr = arrays[spec["data"]]
        return arr[()] if spec["scalar"] else arr
    if kind == "json":
        return spec["value"]
    raise ValueError(f"unknown kind {kind!r} in a figure recipe")


def _unvariable(spec: dict, arrays) -> xr.Variable:
    return xr.Variable(spec["dims"], arrays[spec["data"]], attrs=spec["attrs"])


def _attrs(attrs: dict) -> dict:
    """Attributes as JSON values (numpy numbers and arrays as Python numbers and lists)."""
    out = {}
    for k, v in attrs.items():
        if isinstance(v, np.generic):
            v = v.item()
        elif isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, tuple):
            v = list(v)
        out[str(k)] = v
    return out
