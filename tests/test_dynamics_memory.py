"""The kernels' arrays: one zeroed block, each array on a cache line (``_memory``).

Where the arrays live changes no arithmetic: the suite's bitwise tests (blocks, threads,
stores) run on these arrays. Here: they are what ``numpy.zeros`` would give (zeroed,
C-contiguous, writable, disjoint), each starts on a 64-byte cache line, staggered within
its page, and the kernels' state and buffers are such arrays (numpy's own start 16
bytes into a line, on which the kernels ran slower: ``_memory``'s docs).
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest

from gridnoise.dynamics import _memory


def test_the_arrays_are_zeroed_contiguous_writable_and_disjoint():
    shapes = [(2869, 64), (5, 2869, 64), (64,), (4, 0, 3), (1000, 17), (3,)]
    arrays = _memory.zeros(shapes)
    assert [a.shape for a in arrays] == shapes
    for k, a in enumerate(arrays):
        assert a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable
        assert not a.any()
        a[...] = k + 1.0  # each array written alone: no other one changes
    for k, a in enumerate(arrays):
        assert np.all(a == k + 1.0)
    full = [a for a in arrays if a.size]
    for i, a in enumerate(full):
        assert not any(np.shares_memory(a, b) for b in full[i + 1 :])


def test_each_array_starts_on_a_cache_line_staggered_within_its_page():
    arrays = _memory.zeros([(2869, 64)] * 70 + [(3,), (0,), (2869, 32)])
    full = [k for k, a in enumerate(arrays) if a.size]  # an empty one has no place
    places = [arrays[k].ctypes.data % _memory.PAGE for k in full]
    assert places == [(_memory.STAGGER * k) % _memory.PAGE for k in full]
    assert all(p % 64 == 0 for p in places)
    # the same row of any 64 consecutive arrays: 64 different places in a page
    assert len(set(places[:64])) == 64


def test_the_block_outlives_all_but_one_of_its_arrays():
    a, b = _memory.zeros([(2869, 64), (2869, 64)])
    b[...] = 2.5
    del a
    assert np.all(b == 2.5) and b.sum() == 2.5 * b.size


@pytest.mark.parametrize("scheme", ["rk4", "ros34pw2"])
def test_the_kernel_state_and_buffers_start_on_cache_lines(shipped_grid, operating_point, scheme):
    from gridnoise.dynamics import SwingSystem
    from gridnoise.dynamics._simulate import _kernel, _resolve
    from gridnoise.inertia import inertia_profile
    from gridnoise.noise import LevyNoise

    grid = shipped_grid("case118")
    system = SwingSystem.from_grid(
        grid, operating_point("case118").theta, *inertia_profile(grid, "homogeneous", m=1.0, d=0.5)
    )
    job = _resolve(
        system,
        LevyNoise(sigma=0.02, skewness=-0.5, kurtosis=2.0, tau0=0.5),
        [0],
        dt=0.01,
        duration=1.0,
        burn_in=0.0,
        realisations=64,
        seed=5,
        dynamics="nonlinear",
        scheme=scheme,
        sample_every=1,
        observe=[3, 1],
        chunk=None,
        threads=1,
        noise_substeps=1,
        observables=(),
    )
    kernel = _kernel(job, n_slots=4, batch=2)
    swept = [kernel.d, kernel.w, kernel.buf, kernel.moments, *kernel.work]
    assert [a.ctypes.data % 64 for a in swept] == [0] * len(swept)
    assert len({a.ctypes.data % _memory.PAGE for a in swept}) == len(swept)


def test_doctests():
    result = doctest.testmod(_memory)
    assert result.attempted > 0 and result.failed == 0
