"""Whether a scheme's kernels are already compiled in numba's cache (a cheap look).

A cold cache costs a run its first tens of seconds: numba compiles the block kernels
(and the streaming statistics) in every worker process. :func:`kernels_cached` reads
the cache index of each scheme's block kernel, without compiling anything, so that the
command line can say why the first run waits.
"""

from __future__ import annotations

from collections.abc import Iterable

from ._rk4 import rk4_block
from ._stiff import ros_block
from ._timestep import Scheme

__all__ = ["COMPILE_SECONDS", "compile_seconds", "kernels_cached"]

_BLOCK_KERNELS = {Scheme.RK4: rk4_block, Scheme.ROS34PW2: ros_block}

#: CPU seconds numba takes to compile, on one quiet core of an AMD EPYC (Zen 5, numba
#: 0.68): what every scheme's first job needs (streaming statistics, theory kernels), and
#: each scheme's block kernel and its stages.
COMPILE_SECONDS = {"shared": 10.0, Scheme.RK4: 15.0, Scheme.ROS34PW2: 10.0}


def _cached(dispatcher) -> bool:
    """True if the dispatcher's cache index holds code for this machine and source."""
    cache = getattr(dispatcher, "_cache", None)
    try:
        index = cache._cache_file._load_index()  # {} when missing or stale (source edited)
        magic = dispatcher.targetctx.codegen().magic_tuple()
    except Exception:  # noqa: BLE001 (numba internals moved: no claim either way)
        return True
    return any(key[1] == magic for key in index)


def kernels_cached(schemes: Iterable[Scheme | str]) -> bool:
    """True if the block kernel of every scheme in ``schemes`` is in numba's cache.

    ``auto`` stands for both schemes. Reads the cache index only: nothing compiles.
    """
    wanted: set[Scheme] = set()
    for s in schemes:
        s = Scheme.parse(s)
        wanted |= set(_BLOCK_KERNELS) if s is Scheme.AUTO else {s}
    return all(_cached(_BLOCK_KERNELS[s]) for s in wanted)


def compile_seconds(schemes: Iterable[Scheme | str]) -> float:
    """About how long (s) a worker compiles the kernels of ``schemes`` on a cold cache."""
    wanted = {Scheme.parse(s) for s in schemes}
    if Scheme.AUTO in wanted:
        wanted = set(_BLOCK_KERNELS)
    return COMPILE_SECONDS["shared"] + sum(COMPILE_SECONDS[s] for s in wanted)
