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

import numpy as np

__all__: list[str] = []

#: Bytes of a cache line on the x86-64 machines this runs on (Intel and AMD).
CACHE_LINE = 64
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


def line_aligned_zeros(shape, dtype=np.float64) -> np.ndarray:
    """Zeros, C-contiguous, whose first element starts a cache line (:data:`CACHE_LINE`).

    The threads of ``simulate(threads=...)`` write disjoint column ranges of the same
    ``(..., N, R)`` arrays, split at multiples of :data:`ALIGN` columns (64 bytes of
    float64). With the array's start on a line boundary and R a multiple of
    :data:`ALIGN`, every row and every split then fall on line boundaries too, so no two
    threads ever write the same cache line. numpy's own allocations start 16 bytes into a
    line: the line at each split then holds both threads' columns, and passing it between
    the cores on every write made two threads 4.5× slower than one on an AMD EPYC
    (pegase2869, R = 64: 45.5 against 205.7 M node-steps/s).
    """
    dtype = np.dtype(dtype)
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    nbytes = math.prod(shape) * dtype.itemsize
    raw = np.zeros(nbytes + CACHE_LINE, dtype=np.uint8)
    start = -raw.ctypes.data % CACHE_LINE
    return raw[start : start + nbytes].view(dtype).reshape(shape)
