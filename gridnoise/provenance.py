"""What a figure file says about where it came from: the config fingerprint and version.

``gridnoise report`` writes every figure with :func:`figure_metadata` of its store: the
fingerprint of the config that made the store (:func:`gridnoise.jobs.fingerprint`, the
store's ``sweep_config_fingerprint``), the config's name and the gridnoise version that
drew it. PNG files carry them as text chunks under :data:`FINGERPRINT`, :data:`VERSION`
and :data:`CONFIG`; PDF and SVG files, whose metadata keys are fixed, carry them in
``Keywords`` as ``key=value`` words. :func:`read_figure_metadata` reads them back from
any of the three, so a committed figure can be checked against its config
(``python -m gridnoise.docs --check``).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

__all__ = ["CONFIG", "FINGERPRINT", "VERSION", "figure_metadata", "read_figure_metadata"]

#: Metadata key of the config fingerprint (16 hex digits, :func:`gridnoise.jobs.fingerprint`).
FINGERPRINT = "gridnoise-config-fingerprint"
#: Metadata key of the gridnoise version that drew the figure.
VERSION = "gridnoise-version"
#: Metadata key of the config's name.
CONFIG = "gridnoise-config"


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


def figure_metadata(store_or_ds: str | os.PathLike | Any, fmt: str = "png") -> dict[str, Any]:
    """The ``metadata=`` of :meth:`matplotlib.figure.Figure.savefig` for a store's figures.

    Parameters
    ----------
    store_or_ds : str, os.PathLike or xarray.Dataset
        A sweep store (its ``zarr.json`` is read) or its dataset (its ``attrs``).
    fmt : {"png", "pdf", "svg"}
        The file format (a leading dot is ignored).

    Returns
    -------
    dict
        PNG: text chunks :data:`FINGERPRINT`, :data:`VERSION`, :data:`CONFIG` and
        ``Software``; PDF and SVG: ``Creator`` and ``Keywords`` holding the same
        ``key=value`` words (their metadata keys are fixed).
    """
    from gridnoise import __version__

    attrs = _store_attrs(store_or_ds)
    words = {
        FINGERPRINT: str(attrs.get("sweep_config_fingerprint", "")),
        VERSION: __version__,
        CONFIG: _config_name(attrs),
    }
    creator = f"gridnoise {__version__}"
    fmt = fmt.lstrip(".").lower()
    if fmt == "png":
        return {**words, "Software": creator}
    keywords = " ".join(f"{k}={v}" for k, v in words.items())
    return {"Creator": creator, "Keywords": keywords}


def read_figure_metadata(path: str | os.PathLike) -> dict[str, str]:
    """The :data:`FINGERPRINT`, :data:`VERSION` and :data:`CONFIG` a figure file carries.

    Empty for a file without them (a figure not drawn by ``gridnoise report``). Reads
    PNG text chunks (Pillow), and the ``Keywords`` of a PDF's info dictionary or an
    SVG's metadata.
    """
    path = Path(path)
    if path.suffix.lower() == ".png":
        from PIL import Image

        with Image.open(path) as im:
            text = dict(getattr(im, "text", {}) or {})
        return {k: v for k, v in text.items() if k in (FINGERPRINT, VERSION, CONFIG)}
    raw = path.read_bytes().decode("latin-1")
    found = re.findall(rf"({FINGERPRINT}|{VERSION}|{CONFIG})=([^\s)<]*)", raw)
    return dict(found)
