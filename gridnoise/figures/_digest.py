"""A digest of what a figure draws: its artists' data and style, walked from the Figure.

:func:`figure_digest` hashes, for every artist of a :class:`matplotlib.figure.Figure`
(axes, lines, collections, patches, texts, legends, colorbars), the data it draws (line
vertices, scatter offsets and sizes, mapped values, colour limits) and its style (colours,
line widths and styles, markers, font sizes and families, text, tick locators, formatters
and the labelled tick values, axis scales and limits, the figure's size). It is computed
from the figure as built, before it is drawn: nothing depends on font metrics, the
FreeType version or the renderer, so the same figure gives the same digest on every
machine.

Numbers enter the digest rounded to :data:`SIGNIFICANT_DIGITS` significant digits
(decimal, correctly rounded), and values below 1e-12 of the largest in their array as
zero, so that the last bits of a value computed while the figure is built (a logarithm,
a sum in another order on another CPU) do not change it; a change of the data a figure
shows or of its style does.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.axis import Axis, Tick
from matplotlib.figure import Figure

__all__ = ["SIGNIFICANT_DIGITS", "figure_digest", "figure_digest_lines"]

#: Significant digits of every number in the digest. Eight keep any change of the data a
#: figure shows (its values are statistics with errors of 1e-3 and more) and make a flip
#: of the last rounded digit by a few-ulp difference a 1e-8-per-value event.
SIGNIFICANT_DIGITS = 8

#: Values of an array below this fraction of its largest magnitude enter the digest as 0:
#: what is mathematically zero comes out of a computation as ±1e-17 or so, in bits
#: that differ between CPUs.
_NEGLIGIBLE = 1e-12

#: Getters read from every artist that has them: ``name: getter``.
_GETTERS = (
    "xydata",
    "offsets",
    "sizes",
    "array",
    "clim",
    "facecolor",
    "edgecolor",
    "color",
    "linewidth",
    "linestyle",
    "drawstyle",
    "marker",
    "markersize",
    "markerfacecolor",
    "markeredgecolor",
    "markeredgewidth",
    "fillstyle",
    "hatch",
    "fill",
    "alpha",
    "label",
    "zorder",
    "visible",
    "text",
    "fontsize",
    "fontfamily",
    "fontweight",
    "fontstyle",
    "rotation",
    "horizontalalignment",
    "verticalalignment",
    "position",
    "extent",
    "interpolation",
)


def figure_digest(fig: Figure) -> str:
    """SHA-256 (hex) of what ``fig`` draws: :func:`figure_digest_lines` joined.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure as built; call it before drawing or saving the figure (drawing moves
        artists by their text extents, which depend on the fonts installed).

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    text = "\n".join(figure_digest_lines(fig))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def figure_digest_lines(fig: Figure) -> list[str]:
    """The lines :func:`figure_digest` hashes, ``path: property = value`` (for diffs)."""
    lines = [
        f"figure: size = {_text(fig.get_size_inches())}",
        f"figure: dpi = {_text(fig.dpi)}",
        f"figure: layout = {type(fig.get_layout_engine()).__name__}",
    ]
    for path, artist in _walk(fig, "figure"):
        lines += [f"{path}: {line}" for line in _describe(artist, fig)]
    return lines


def _walk(artist: Artist, path: str) -> Iterator[tuple[str, Any]]:
    """Every artist below ``artist`` with its path (class names and positions)."""
    for k, child in enumerate(artist.get_children()):
        if isinstance(child, Tick):  # ticks are made lazily: described by their axis
            continue
        here = f"{path}/{k}:{type(child).__name__}"
        yield here, child
        if not isinstance(child, Axis):
            yield from _walk(child, here)
        else:
            for j, sub in enumerate((child.label, child.offsetText)):
                yield f"{here}/{j}:Text", sub


def _describe(artist, fig: Figure) -> list[str]:
    if isinstance(artist, Axis):
        return _axis_lines(artist)
    out = []
    if isinstance(artist, Axes):
        out += [
            f"position = {_text(artist.get_position().bounds)}",
            f"scale = {artist.get_xscale()} {artist.get_yscale()}",
            f"limits = {_text(artist.get_xlim())} {_text(artist.get_ylim())}",
            f"aspect = {_text(artist.get_aspect())} {artist.get_adjustable()}",
            f"frame = {artist.get_frame_on()} {artist.axison}",
        ]
    for name in _GETTERS:
        getter = getattr(artist, f"get_{name}", None)
        if getter is None:
            continue
        try:
            value = getter()
        except (TypeError, ValueError, AttributeError, NotImplementedError):
            continue
        out.append(f"{name} = {_text(value)}")
    out += _geometry(artist)
    cmap = getattr(artist, "get_cmap", None)
    if cmap is not None and getattr(artist, "get_array", lambda: None)() is not None:
        norm = artist.norm
        out.append(f"cmap = {cmap().name} {type(norm).__name__} {_text((norm.vmin, norm.vmax))}")
    transform = getattr(artist, "get_transform", None)
    if transform is not None and not isinstance(artist, (Axes, Figure)):
        out.append(f"coordinates = {_coordinates(artist, transform(), fig)}")
    return out


def _geometry(artist) -> list[str]:
    """Vertices of patches (in their own coordinates) and of collections' paths."""
    out = []
    if hasattr(artist, "get_patch_transform") and hasattr(artist, "get_path"):
        try:
            verts = artist.get_patch_transform().transform(artist.get_path().vertices)
        except (ValueError, AttributeError):
            verts = None
        if verts is not None:
            out.append(f"vertices = {_text(verts)}")
    elif hasattr(artist, "get_paths"):
        paths = artist.get_paths() or []
        sizes = [len(p.vertices) for p in paths]
        out.append(f"paths = {_text(sizes)}")
        if paths:
            verts = np.concatenate([np.asarray(p.vertices, float).reshape(-1, 2) for p in paths])
            codes = [p.codes for p in paths if p.codes is not None]
            out.append(f"path vertices = {_text(verts)}")
            out.append(f"path codes = {_text(np.concatenate(codes)) if codes else None}")
    if hasattr(artist, "xyann"):  # an annotation: the point it marks, besides its text
        names = [
            c if isinstance(c, str) else type(c).__name__
            for c in (artist.xycoords, artist.anncoords)
        ]
        out.append(f"annotated = {_text(artist.xy)} {_text(names)}")
    return out


def _coordinates(artist, transform, fig: Figure) -> str:
    ax = getattr(artist, "axes", None)
    named = [("figure", fig.transFigure)]
    if ax is not None:
        named = [
            ("data", ax.transData),
            ("axes", ax.transAxes),
            ("x-axis", ax.get_xaxis_transform()),
            ("y-axis", ax.get_yaxis_transform()),
            *named,
        ]
    for name, t in named:
        if transform is t:
            return name
    return type(transform).__name__


def _axis_lines(axis: Axis) -> list[str]:
    """Scale, locators, formatters, the labelled ticks in view and the ticks' style."""
    lo, hi = sorted(axis.get_view_interval())
    locs = np.asarray(axis.get_major_locator()(), dtype=float)
    locs = locs[(locs >= lo - 1e-12 * abs(lo)) & (locs <= hi + 1e-12 * abs(hi))]
    labels = axis.get_major_formatter().format_ticks(locs) if locs.size else []
    tick = axis.get_major_ticks(1)[0]
    return [
        f"scale = {axis.get_scale()}",
        f"locators = {_locator(axis.get_major_locator())} {_locator(axis.get_minor_locator())}",
        f"formatters = {type(axis.get_major_formatter()).__name__} "
        f"{type(axis.get_minor_formatter()).__name__}",
        f"ticks = {_text(locs)}",
        f"tick labels = {_text(labels)}",
        f"tick params = {_text(sorted(axis.get_tick_params().items()))}",
        f"tick style = {_text(tick.label1.get_fontsize())} {_text(tick.tick1line.get_markersize())} "
        f"{_text(tick.tick1line.get_markeredgewidth())} {_text(tick.tick1line.get_marker())}",
    ]


def _locator(loc) -> str:
    """A locator's class and its plain settings (not its axis)."""
    settings = {
        k: v
        for k, v in sorted(vars(loc).items())
        if k != "axis" and isinstance(v, (int, float, str, bool, tuple, list, np.ndarray))
    }
    return f"{type(loc).__name__}{_text(list(settings.items()))}"


def _text(value) -> str:
    """``value`` as text, every number to :data:`SIGNIFICANT_DIGITS` significant digits."""
    if isinstance(value, str):
        return repr(value)
    if value is None or isinstance(value, bool):
        return str(value)
    if isinstance(value, dict):
        return _text(sorted(value.items()))
    if isinstance(value, (list, tuple)) and not _numeric(value):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    arr = np.ma.filled(np.ma.asarray(value, dtype=float), np.nan) if _numeric(value) else None
    if arr is None:
        return repr(value)
    if arr.ndim == 0:
        return f"{float(arr) + 0.0:.{SIGNIFICANT_DIGITS}g}"
    flat = arr.ravel() + 0.0
    finite = np.abs(flat[np.isfinite(flat)])
    if finite.size:  # round-off about zero (a difference of equal terms) is zero
        flat = np.where(np.abs(flat) < _NEGLIGIBLE * finite.max(), 0.0, flat)
    flat = np.char.mod(f"%.{SIGNIFICANT_DIGITS}g", flat)
    return f"{list(arr.shape)}(" + ",".join(flat.tolist()) + ")"


def _numeric(value) -> bool:
    if isinstance(value, (int, float, np.number)):
        return True
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        return False
    return arr.dtype.kind in "biuf" and arr.size >= 0 and arr.dtype != object
