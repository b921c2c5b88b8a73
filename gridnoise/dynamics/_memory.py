"""The kernels' arrays in one block of memory, each starting on a cache line.

numpy aligns an array's data to 16 bytes: the (N, R) arrays that the kernels sweep row
by row started 16 bytes past a cache line (or 32, or 48), so most 64-byte vector loads
and stores of their AVX-512 loops straddled two cache lines. :func:`zeros` carves all
the arrays of a kernel from one anonymous private mapping (page-aligned, zeroed by the
system), each array on a cache line, so each row of R = 8k doubles is whole lines. The
k-th array starts 192·k bytes (mod 4 KiB) past a page boundary, so that the same row of
different arrays, which one loop iteration touches, falls in different sets of an L1
cache of 4 KiB per way instead of all in one (on Intel cores it also keeps a load from
waiting for an unrelated store whose address matches in the low 12 bits; neither effect
measured here).

Measured on an AMD EPYC (Zen 5, AVX-512, 1 MB of L2 per core), pegase2869 at R = 64,
``python benchmarks/kernel_rates.py`` six times alternating with the code before:
ROS34PW2 (``realistic``) 71.9 -> 90.1 M node-steps/s (medians; faster in all six
pairs), RK4 (``homogeneous``) 204.6 -> 216.1 M (in five of six). ``docs/performance.md`` has the
runs and one-off timings of other layouts (arrays on 64-byte boundaries in numpy's
allocations; all on page boundaries; the block advised into 2 MiB pages), none faster
beyond the runs' noise. Placement changes no arithmetic: the kernels compute the same
bits.
"""

from __future__ import annotations

import mmap
from collections.abc import Sequence

import numpy as np

__all__: list[str] = []

#: The block starts on a page boundary (bytes).
PAGE = 4096
#: The k-th array starts ``STAGGER * k`` bytes (mod :data:`PAGE`) past a page boundary:
#: three 64-byte cache lines (3 and the 64 lines of a page are coprime: 64 places).
STAGGER = 192


def zeros(shapes: Sequence[tuple[int, ...]]) -> list[np.ndarray]:
    """Zeroed, C-contiguous float64 arrays of ``shapes``, each on a cache line.

    One block of memory holds them all (an anonymous private mapping where the system
    has one, else one numpy buffer); it lives as long as any of the arrays, or a view
    of one, does. The arrays do not overlap; the k-th starts :data:`STAGGER` · k bytes
    (mod :data:`PAGE`) past a page boundary.

    Examples
    --------
    >>> a, b = zeros([(3, 4), (2,)])
    >>> a.shape, b.shape, float(a.sum() + b.sum())
    ((3, 4), (2,), 0.0)
    >>> a.ctypes.data % PAGE, b.ctypes.data % PAGE
    (0, 192)
    """
    shapes = [tuple(int(k) for k in s) for s in shapes]
    sizes = [8 * int(np.prod(s, dtype=np.int64)) for s in shapes]
    offsets, end = [], 0
    for k, size in enumerate(sizes):
        start = -(-end // PAGE) * PAGE + (STAGGER * k) % PAGE
        offsets.append(start)
        end = start + size
    block = _block(max(-(-end // PAGE) * PAGE, PAGE))  # whole pages, at least one
    return [
        block[off : off + size].view(np.float64).reshape(shape)
        for off, size, shape in zip(offsets, sizes, shapes, strict=True)
    ]


def _block(nbytes: int) -> np.ndarray:
    """``nbytes`` zeroed bytes starting on a page boundary."""
    if hasattr(mmap, "MAP_PRIVATE") and hasattr(mmap, "MAP_ANONYMOUS"):
        region = mmap.mmap(-1, nbytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
        block = np.frombuffer(region, dtype=np.uint8)  # page-aligned
        if block.ctypes.data % PAGE == 0:
            return block
    raw = np.zeros(nbytes + PAGE, dtype=np.uint8)
    start = (-raw.ctypes.data) % PAGE
    return raw[start : start + nbytes]
