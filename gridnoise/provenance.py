"""What a figure file says about where it came from: the config fingerprint and version,
and, for the figures of ``docs/figures/``, the digest of what it draws and its data.

``gridnoise report`` writes every figure with :func:`figure_metadata` of its store: the
fingerprint of the config that made the store (:func:`gridnoise.jobs.fingerprint`, the
store's ``sweep_config_fingerprint``), the config's name and the gridnoise version that
drew it. PNG files carry them as text chunks under :data:`FINGERPRINT`, :data:`VERSION`
and :data:`CONFIG`; PDF and SVG files, whose metadata keys are fixed, carry them in
``Keywords`` as ``key=value`` words. :func:`read_figure_metadata` reads them back from
any of the three, so a committed figure can be checked against its config
(``python -m gridnoise.docs --check``). ``python -m gridnoise.docs`` adds :data:`DIGEST`
(:func:`gridnoise.figures.figure_digest` of the figure as drawn) and :data:`DATA` (the
figure's function and data, :class:`gridnoise.recipes.FigureRecipe`), so that the check
draws the figure again with today's code and finds one drawn in another style.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

__all__ = [
    "CONFIG",
    "DATA",
    "DIGEST",
    "FINGERPRINT",
    "VERSION",
    "figure_metadata",
    "read_figure_metadata",
]

#: Metadata key of the config fingerprint (16 hex digits, :func:`gridnoise.jobs.fingerprint`).
FINGERPRINT = "gridnoise-config-fingerprint"
#: Metadata key of the gridnoise version that drew the figure.
VERSION = "gridnoise-version"
#: Metadata key of the config's name.
CONFIG = "gridnoise-config"
#: Metadata key of the digest of what the figure draws (:func:`gridnoise.figures.figure_digest`).
DIGEST = "gridnoise-figure-digest"
#: Metadata key (PNG only) of the data the figure was drawn from
#: (:meth:`gridnoise.recipes.FigureRecipe.encode`).
DATA = "gridnoise-figure-data"
_KEYS = (FINGERPRINT, VERSION, CONFIG, DIGEST, DATA)


def _store_attrs(store_or_ds) -> dict[str, Any]:
    if hasattr(store_or_ds, "attrs"):
        return dict(store_or_ds.attrs)
    meta = json.loads((Path(store_or_ds) / "zarr.json").read_text(encoding="utf-8"))
    return dict(meta.get("attributes", {}))


def _config_name(attrs: dict[str, Any]) -> str:
    import yaml

    try:
        cfg = yaml.safe_load(attrs.get("config") or "") or {}
    except yaml.YAMLError:
        return ""
    return str(cfg.get("name", "")) if isinstance(cfg, dict) else ""


def figure_metadata(
    store_or_ds: str | os.PathLike | Any,
    fmt: str = "png",
    *,
    digest: str | None = None,
    data: str | None = None,
) -> dict[str, Any]:
    """The ``metadata=`` of :meth:`matplotlib.figure.Figure.savefig` for a store's figures.

    Parameters
    ----------
    store_or_ds : str, os.PathLike or xarray.Dataset
        A sweep store (its ``zarr.json`` is read) or its dataset (its ``attrs``).
    fmt : {"png", "pdf", "svg"}
        The file format (a leading dot is ignored).
    digest : str, optional
        The digest of what the figure draws, stored under :data:`DIGEST`.
    data : str, optional
        The figure's data (:meth:`gridnoise.recipes.FigureRecipe.encode`), stored under
        :data:`DATA` (PNG only).

    Returns
    -------
    dict
        PNG: text chunks :data:`FINGERPRINT`, :data:`VERSION`, :data:`CONFIG` and
        ``Software`` (and :data:`DIGEST`, :data:`DATA` where given); PDF and SVG:
        ``Creator`` and ``Keywords`` holding the same ``key=value`` words (their metadata
        keys are fixed), without the data.

    Raises
    ------
    ValueError
        For ``data`` with a PDF or SVG file.
    """
    from gridnoise import __version__

    attrs = _store_attrs(store_or_ds)
    words = {
        FINGERPRINT: str(attrs.get("sweep_config_fingerprint", "")),
        VERSION: __version__,
        CONFIG: _config_name(attrs),
    }
    if digest is not None:
        words[DIGEST] = digest
    creator = f"gridnoise {__version__}"
    fmt = fmt.lstrip(".").lower()
    if fmt == "png":
        return {**words, **({DATA: data} if data is not None else {}), "Software": creator}
    if data is not None:
        raise ValueError("a figure's data is stored in PNG files only")
    keywords = " ".join(f"{k}={v}" for k, v in words.items())
    return {"Creator": creator, "Keywords": keywords}


def read_figure_metadata(path: str | os.PathLike) -> dict[str, str]:
    """The :data:`FINGERPRINT`, :data:`VERSION`, :data:`CONFIG`, :data:`DIGEST` and
    :data:`DATA` a figure file carries (those it has).

    Empty for a file without them (a figure not drawn by ``gridnoise report``). Reads
    PNG text chunks (Pillow), and the ``Keywords`` of a PDF's info dictionary or an
    SVG's metadata.
    """
    path = Path(path)
    if path.suffix.lower() == ".png":
        from PIL import Image

        with Image.open(path) as im:
            text = dict(getattr(im, "text", {}) or {})
        return {k: v for k, v in text.items() if k in _KEYS}
    raw = path.read_bytes().decode("latin-1")
    found = re.findall(rf"({FINGERPRINT}|{VERSION}|{CONFIG}|{DIGEST})=([^\s)<]*)", raw)
    return dict(found)
