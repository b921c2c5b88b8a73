"""Realisation blocks: how many realisations a kernel advances together, and on which threads.

A kernel advances a block of realisations (columns of its ``(N, R)`` arrays) through
all the steps of a call before it moves to the next block; the threads of
``simulate(threads=...)`` take whole blocks. ``simulate(chunk=...)`` and
``simulation.block`` set the block. Neither the block nor the thread count changes
results: every column sees the same sequence of IEEE operations whatever the block and
the thread that runs it.

The automatic block is at most :data:`MAX_BLOCK` columns, evened out. It is not sized
from the caches, because on this layout a cache-sized block never paid, measured on
pegase2869 with R = 64 and RK4:

- On an Intel Xeon with 2 MB of L2 and a large shared L3, blocks below 32 columns ran
  slower: 8 columns gave 15 M node-steps/s against 47 M for 64.
- On an AMD EPYC with 512 KB of L2 per core and 32 MB of L3 shared by 2 cores, a
  16.5 MB budget gave blocks of 56 + 8 columns at 20.0 M node-steps/s, 32 + 32 ran at
  18.1 M and one block of all 64 at 28.3 M. These are CPU times, medians of 3 runs of
  290 steps, under a load of about 10 from other work.

Every inner loop runs over the block's columns of one row, so a shorter block shortens
the vectorised loops more than it saves in L3 traffic. A working set that fits the
512 KB L2 would need blocks of 1 or 2 columns on pegase2869 (about 275 kB per
realisation).
"""

from __future__ import annotations

import math

__all__: list[str] = []

#: Largest automatic block (columns): measured best on N = 2000–2869, R = 64.
MAX_BLOCK = 64
#: Blocks are multiples of this many columns (one AVX-512 vector of doubles).
ALIGN = 8


def block_size(n_real: int, threads: int = 1) -> int:
    """Realisations per block: at most :data:`MAX_BLOCK`, one size for all of a thread's.

    Small enough that every thread gets a block (at most ⌈R / threads⌉, rounded up to
    :data:`ALIGN`), never more than R; then evened out, so that a thread's columns split
    into blocks of one size (rounded up to :data:`ALIGN`) instead of full blocks and a
    short remainder.

    Parameters
    ----------
    n_real : int
        R.
    threads : int
        Threads sharing the realisations.

    Examples
    --------
    >>> block_size(64)
    64
    >>> block_size(64, threads=2)
    32
    >>> block_size(100)
    56
    >>> block_size(5)
    5
    """
    per_thread = math.ceil(n_real / max(threads, 1))
    block = min(MAX_BLOCK, math.ceil(per_thread / ALIGN) * ALIGN)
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
