"""Canonical JSON and short digests: the identity of jobs, draws and sweeps."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["canonical_json", "digest", "digest_int", "identity", "to_builtin"]


def to_builtin(value: Any) -> Any:
    """Convert numpy scalars and arrays, tuples and mappings to plain JSON types.

    Parameters
    ----------
    value : Any
        A scalar, array, sequence or mapping made of JSON-representable leaves.

    Returns
    -------
    Any
        The same value built from ``dict``, ``list``, ``str``, ``int``, ``float``,
        ``bool`` and ``None`` only.

    Raises
    ------
    TypeError
        If a leaf has no JSON representation.
    """
    if type(value) in (tuple, list) and all(type(v) in (int, str) for v in value):
        return list(value)  # the common case (a placement's bus indices), at C speed
    if isinstance(value, np.ndarray):
        return [to_builtin(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return to_builtin(value.item())
    if isinstance(value, Mapping):
        return {str(k): to_builtin(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_builtin(v) for v in value]
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return repr(value)  # JSON has no inf/nan; keep them distinct
        return value
    raise TypeError(f"value {value!r} of type {type(value).__name__} has no JSON representation")


def canonical_json(value: Any) -> str:
    """Serialise ``value`` to compact JSON with sorted keys (a stable text identity).

    Floats are written with ``repr`` (shortest round-trip form), so equal values
    give equal text on every platform.
    """
    return json.dumps(to_builtin(value), sort_keys=True, separators=(",", ":"))


def digest(value: Any, size: int = 8) -> str:
    """Hex BLAKE2b digest of the canonical JSON of ``value`` (``2 * size`` characters)."""
    return hashlib.blake2b(canonical_json(value).encode(), digest_size=size).hexdigest()


def digest_int(value: Any) -> int:
    """Non-negative 64-bit integer digest of ``value`` (used in seed spawn keys)."""
    return int(digest(value, size=8), 16)


def identity(value: Any) -> Any:
    """:func:`to_builtin` of ``value``, or its ``str`` when it has no JSON form.

    Used in fingerprints, which must not change with library versions (so no
    ``repr`` of numpy scalars, whose form changed in numpy 2).
    """
    try:
        return to_builtin(value)
    except TypeError:
        return str(value)
