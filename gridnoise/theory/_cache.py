"""A small per-process cache of eigendecompositions, keyed by the content of their inputs.

Sweep jobs call :func:`gridnoise.theory.stationary_cumulants` once each, many on the same
grid and inertia profile; the eigendecomposition (seconds to minutes) is the same for all
of them. Results are bit-identical with or without the cache (the key is a digest of the
exact input bytes), so functions stay pure in effect.
"""

from __future__ import annotations

import collections
import hashlib
import threading

import numpy as np
import scipy.sparse as sp

__all__ = ["CACHE_MAX_NODES", "cached"]

#: Only eigendecompositions of networks up to this size are kept (memory ~ 3 * 8 N^2 B).
CACHE_MAX_NODES = 5000
_MAX_ENTRIES = 2

_lock = threading.Lock()
_entries: collections.OrderedDict[tuple, object] = collections.OrderedDict()


def _digest(*arrays) -> str:
    h = hashlib.blake2b(digest_size=20)
    for a in arrays:
        if a is None:
            h.update(b"none")
        elif sp.issparse(a):
            csr = sp.csr_matrix(a)
            csr.sort_indices()
            for part in (csr.indptr, csr.indices, csr.data):
                h.update(np.ascontiguousarray(part).tobytes())
            h.update(repr(csr.shape).encode())
        else:
            arr = np.ascontiguousarray(a)
            h.update(arr.tobytes())
            h.update(repr((arr.shape, arr.dtype.str)).encode())
    return h.hexdigest()


def cached(kind: str, compute, L, *arrays):
    """``compute(L, *arrays)``, memoised on the bytes of ``L`` and ``arrays``.

    Parameters
    ----------
    kind : str
        Name of the computation (part of the key).
    compute : callable
        Pure function of ``(L, *arrays)``.
    L : ndarray or sparse matrix, shape (N, N)
    *arrays : ndarray or None
    """
    if L.shape[0] > CACHE_MAX_NODES:
        return compute(L, *arrays)
    key = (kind, _digest(L, *arrays))
    with _lock:
        if key in _entries:
            _entries.move_to_end(key)
            return _entries[key]
    value = compute(L, *arrays)
    with _lock:
        _entries[key] = value
        while len(_entries) > _MAX_ENTRIES:
            _entries.popitem(last=False)
    return value
