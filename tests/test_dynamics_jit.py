"""The kernels' compiler: numba with array arguments declared not to overlap."""

from __future__ import annotations

import re

import numba as nb
import numpy as np

from gridnoise.dynamics._jit import kernel
from gridnoise.dynamics._rk4 import _stage_middle


def _axpy(x, y, out, a):
    for i in range(x.shape[0]):
        for r in range(x.shape[1]):
            out[i, r] = y[i, r] + a * x[i, r]


def _noalias_pointers(fn) -> int:
    """How many pointer arguments of the compiled function LLVM may treat as not aliased."""
    ir = fn.inspect_llvm(fn.signatures[0])
    define = next(line for line in ir.splitlines() if line.startswith("define") and "_axpy" in line)
    return len(re.findall(r"noalias", define))


def test_kernel_declares_the_array_arguments_noalias_and_plain_njit_does_not():
    # the promise that lets LLVM vectorise short rows without run-time overlap checks
    # (numba's noalias flag): one noalias per array data pointer beyond numba's own two
    # (its return and exception pointers), which plain njit also marks
    x, y, out = (np.ones((3, 5)) for _ in range(3))
    plain = nb.njit(_axpy)
    fast = kernel(_axpy, cache=False)  # the IR of cached code cannot be inspected
    plain(x, y, out, 2.0)
    fast(x, y, out, 2.0)
    assert _noalias_pointers(fast) >= _noalias_pointers(plain) + 3


def test_kernel_gives_the_bits_of_plain_njit_at_every_row_length():
    # vectorised or scalar, a column sees the same operations: the stage's bits at row
    # lengths below, at and above the vector widths
    rng = np.random.default_rng(4)
    plain = nb.njit(_stage_middle.py_func)
    for r in (1, 7, 8, 31, 32, 33, 64, 67):
        n = 11
        arrays = [rng.normal(size=(n, r)) for _ in range(7)]
        copies = [a.copy() for a in arrays]
        nodes = (rng.normal(size=n), rng.random(n) + 0.5, rng.random(n) + 0.5, rng.random(n) + 0.5)
        order2 = rng.random(n) < 0.5
        u0, u1 = np.uint64(0), np.uint64(r)
        _stage_middle(0.005, *arrays, *nodes, order2, u0, u1)
        plain(0.005, *copies, *nodes, order2, u0, u1)
        for a, b in zip(arrays, copies, strict=True):
            assert a.tobytes() == b.tobytes()
