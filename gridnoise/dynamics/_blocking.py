"""Realisation blocks: how many realisations a kernel advances together, and on which threads.

A kernel advances a block of realisations (columns of its ``(N, R)`` arrays) through
all the steps of a call before it moves to the next block, so that the block's
working set stays in the core's caches. The block size comes from the cache sizes
read at run time (Linux sysfs ``/sys/devices/system/cpu/cpu0/cache/index*/``) and the
job's working set per realisation; ``simulate(chunk=...)`` and ``simulation.block``
override it. Neither changes results: every column sees the same sequence of IEEE
operations whatever the block and the thread that runs it.

Measured on pegase2869 (R = 64, RK4, Intel Xeon with 2 MB L2 and a large shared L3):
blocks below 32 columns run *slower* (8 columns: 15 M node-steps/s against 47 M at
64), because the per-row loops over a few realisations cost more in loop overhead
than the L3 traffic they save; so the block is never made smaller than
:data:`MIN_BLOCK` for the sake of the L2, and the cache budget counts the core's share
of the last-level cache. On an AMD EPYC (512 KB L2 per core, 32 MB L3 shared by 2
cores; load ~10 from other work, CPU time, medians of 3 runs of 290 steps) the budget
of 16.5 MB gave blocks of 56 + 8 columns at 20.0 M node-steps/s, 32 + 32 ran at 18.1
and one block of all 64 at 28.3: so :data:`MIN_BLOCK` is 64, the cache budget binds
only above it, and the columns are split into blocks of equal size (never a short
remainder block).
"""

from __future__ import annotations

import logging
import math
from functools import lru_cache
from pathlib import Path

__all__: list[str] = []

logger = logging.getLogger(__name__)

#: Fallback per-core cache budget (bytes) when sysfs says nothing: 2 MB L2 + 2 MB of L3.
FALLBACK_BUDGET = 4 * 2**20
#: Smallest automatic block (columns): shorter loops over realisations lose more in
#: loop overhead than they gain in cache hits (measured, see the module docstring).
MIN_BLOCK = 64
#: Largest automatic block (columns): measured best on N = 2000–2869, R = 64.
MAX_BLOCK = 64
#: Blocks are multiples of this many columns (one AVX-512 vector of doubles).
ALIGN = 8


def _size(text: str) -> int:
    text = text.strip().upper()
    scale = {"K": 2**10, "M": 2**20, "G": 2**30}.get(text[-1:], 1)
    return int(text.rstrip("KMG")) * scale


def _cpu_count(cpu_list: str) -> int:
    count = 0
    for part in cpu_list.strip().split(","):
        lo, _, hi = part.partition("-")
        count += int(hi or lo) - int(lo) + 1
    return count


@lru_cache(maxsize=1)
def cache_budget(root: str = "/sys/devices/system/cpu/cpu0/cache") -> int:
    """Bytes of data cache one core can count on: its L2 plus its share of the L3.

    Read from Linux sysfs (each ``index*`` entry's level, type, size and
    shared_cpu_list); a cache shared by k CPUs counts 1/k. Falls back to
    :data:`FALLBACK_BUDGET` when sysfs is absent or unreadable.
    """
    total = 0
    try:
        for entry in sorted(Path(root).glob("index*")):
            level = int((entry / "level").read_text())
            kind = (entry / "type").read_text().strip()
            if level < 2 or kind not in ("Data", "Unified"):
                continue
            shared = _cpu_count((entry / "shared_cpu_list").read_text())
            total += _size((entry / "size").read_text()) // max(shared, 1)
    except (OSError, ValueError):
        total = 0
    if total <= 0:
        logger.debug("no cache sizes in %s: assuming %d bytes per core", root, FALLBACK_BUDGET)
        return FALLBACK_BUDGET
    return total


def block_size(
    bytes_per_realisation: int, n_real: int, threads: int = 1, budget: int | None = None
) -> int:
    """Realisations per block: the most whose working set fits the core's cache budget.

    Rounded down to a multiple of :data:`ALIGN`, kept within
    [:data:`MIN_BLOCK`, :data:`MAX_BLOCK`], and small enough that every thread gets a
    block (at most ⌈R / threads⌉, rounded up to :data:`ALIGN`), never more than R; then
    evened out, so that a thread's columns split into blocks of one size (rounded up to
    :data:`ALIGN`) instead of full blocks and a short remainder.

    Parameters
    ----------
    bytes_per_realisation : int
        The kernel's working set per realisation (bytes).
    n_real : int
        R.
    threads : int
        Threads sharing the realisations.
    budget : int, optional
        Cache bytes per core; default :func:`cache_budget`.

    Examples
    --------
    >>> block_size(275_000, 64, budget=2 * 2**20)
    64
    >>> block_size(275_000, 64, threads=2, budget=240 * 2**20)
    32
    >>> block_size(275_000, 100, budget=240 * 2**20)
    56
    >>> block_size(275_000, 5, budget=240 * 2**20)
    5
    """
    budget = cache_budget() if budget is None else budget
    fit = budget // max(int(bytes_per_realisation), 1)
    block = min(max(fit // ALIGN * ALIGN, MIN_BLOCK), MAX_BLOCK)
    per_thread = math.ceil(n_real / max(threads, 1))
    block = min(block, math.ceil(per_thread / ALIGN) * ALIGN)
    n_blocks = math.ceil(per_thread / block)  # the same count, of one size
    block = math.ceil(math.ceil(per_thread / n_blocks) / ALIGN) * ALIGN
    return int(max(min(block, n_real), 1))


def column_ranges(n_real: int, block: int, threads: int) -> list[tuple[int, int]]:
    """Split columns 0..R into ``threads`` contiguous ranges of whole blocks.

    >>> column_ranges(64, 16, 2)
    [(0, 32), (32, 64)]
    >>> column_ranges(40, 16, 2)
    [(0, 16), (16, 40)]
    >>> column_ranges(16, 16, 2)
    [(0, 16)]
    """
    n_blocks = math.ceil(n_real / block)
    parts = min(max(threads, 1), n_blocks)
    edges = [min(n_real, block * ((n_blocks * t) // parts)) for t in range(parts + 1)]
    return [(lo, hi) for lo, hi in zip(edges[:-1], edges[1:], strict=True) if hi > lo]
