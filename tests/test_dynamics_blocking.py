"""Realisation blocks and threads change nothing but speed: the same bits, in a store too.

A real sweep (the ``gridnoise`` CLI, local dask workers, a Zarr store on disk) is run
twice with different ``simulation.block``; every array of the two stores must be
bitwise equal (marked slow: ``pytest -m slow``). At the level of :func:`simulate`,
blocks and threads are compared for both schemes with the frequency and flow statistics
and the histograms on.
"""

from __future__ import annotations

import doctest
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import zarr

import gridnoise
from gridnoise.config import parse_config
from gridnoise.dynamics import SwingSystem, _blocking, simulate
from gridnoise.dynamics._blocking import block_size, column_ranges
from gridnoise.grids import load_grid
from gridnoise.inertia import inertia_profile
from gridnoise.jobs import fingerprint
from gridnoise.noise import LevyNoise
from gridnoise.operating_point import solve_operating_point

REPO = Path(gridnoise.__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
CONFIG = textwrap.dedent("""\
    name: blocks
    seed: 11
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1, 2], placements: 1}
    observables: [angle, frequency, flow]
    simulation:
      dt: 0.01
      duration: 6.0
      burn_in: 1.0
      realisations: 12
      observe: [12, 40]
      histogram_bins: 20
    """)


def _arrays(group, prefix=""):
    for key, value in group.members():
        if isinstance(value, zarr.Group):
            yield from _arrays(value, prefix + key + "/")
        else:
            yield prefix + key, value[...]


def _sweep(tmp_path: Path, name: str, *overrides: str) -> Path:
    cfg, store = tmp_path / "blocks.yaml", tmp_path / name
    cfg.write_text(CONFIG)
    args = ["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress", *overrides]
    out = subprocess.run(
        [sys.executable, "-m", "gridnoise", *args],
        capture_output=True,
        text=True,
        env=ENV,
        cwd=tmp_path,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    return store


@pytest.mark.slow  # two CLI sweeps with local workers: 55-93 s on the 2 busy cores
def test_a_fixed_seed_store_is_bitwise_equal_across_block_sizes(tmp_path):
    # 5 columns per block: blocks of 5, 5 and 2 realisations; 12: one block of all
    small = _sweep(tmp_path, "b5.zarr", "simulation.block=5")
    whole = _sweep(tmp_path, "b12.zarr", "simulation.block=12")
    a = dict(_arrays(zarr.open_group(str(small), mode="r")))
    b = dict(_arrays(zarr.open_group(str(whole), mode="r")))
    assert set(a) == set(b)
    assert {"mean", "variance", "frequency_variance", "flow_kurtosis", "histogram"} <= set(a)
    for key in sorted(a):
        x, y = a[key], b[key]
        assert x.dtype == y.dtype and x.shape == y.shape, key
        if x.dtype.kind == "f":  # the bits, NaN positions and payloads included
            assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), key
        else:
            assert np.array_equal(x, y), key
    assert np.isfinite(a["variance"]).all() and (a["variance"] > 0).all()
    attrs = [zarr.open_group(str(p), mode="r").attrs["sweep_fingerprint"] for p in (small, whole)]
    assert attrs[0] == attrs[1]  # a store resumes with another block size


def test_the_block_does_not_enter_the_fingerprint():
    plain = fingerprint(CONFIG)
    blocked = CONFIG.replace("  realisations: 12\n", "  realisations: 12\n  block: 3\n")
    assert parse_config(blocked).simulation.block == 3
    assert fingerprint(blocked) == plain
    more = CONFIG.replace("  realisations: 12\n", "  realisations: 13\n")
    assert fingerprint(more) != plain


def test_a_wrong_block_is_a_config_error():
    bad = CONFIG.replace("  realisations: 12\n", "  realisations: 12\n  block: 0\n")
    with pytest.raises(ValueError, match="simulation.block"):
        parse_config(bad)


@pytest.fixture(scope="module")
def case118():
    grid = load_grid("case118")
    m, d = inertia_profile(grid, "homogeneous", m=1.0, d=0.5)
    return SwingSystem.from_grid(grid, solve_operating_point(grid).theta, m, d)


@pytest.mark.parametrize("scheme", ["rk4", "ros34pw2"])
def test_blocks_and_threads_give_the_same_bits(case118, scheme):
    noise = LevyNoise(sigma=0.02, skewness=-0.5, kurtosis=2.0, tau0=0.5)
    kw = dict(
        dt=0.01,
        duration=4.0,
        burn_in=1.0,
        realisations=11,
        seed=5,
        scheme=scheme,
        observables=("frequency", "flow"),
        observe=[3, 50],
        histogram_bins=16,
        series_every=7,
    )
    ref = simulate(case118, noise, [0, 7], chunk=11, **kw)
    fields = ("mean", "variance", "skewness", "kurtosis", "kurtosis_stderr", "histogram_counts")
    for chunk, threads in ((3, 1), (4, 2), (1, 3), (None, 2)):
        got = simulate(case118, noise, [0, 7], chunk=chunk, threads=threads, **kw)
        for name in fields:
            assert np.array_equal(getattr(got, name), getattr(ref, name)), (chunk, threads, name)
        assert np.array_equal(got.series, ref.series)
        for name, value in ref.observables.items():
            assert np.array_equal(got.observables[name], value, equal_nan=True), name


def test_threads_report_a_loss_of_synchrony(case118):
    from gridnoise.dynamics import SimulationError

    noise = LevyNoise(sigma=50.0, skewness=0.0, kurtosis=0.0, tau0=0.5)
    kw = dict(dt=0.01, duration=5.0, realisations=8, seed=1, scheme="rk4")
    with pytest.raises(SimulationError) as one:
        simulate(case118, noise, [0], chunk=2, **kw)
    with pytest.raises(SimulationError) as two:
        simulate(case118, noise, [0], chunk=2, threads=2, **kw)
    assert one.value.time == two.value.time  # the first failing block, in column order


def test_wrong_threads_or_chunk_are_refused(case118):
    noise = LevyNoise(sigma=0.02, skewness=0.0, kurtosis=0.0, tau0=0.5)
    kw = dict(dt=0.01, duration=1.0, realisations=4, seed=1)
    with pytest.raises(ValueError, match="threads"):
        simulate(case118, noise, [0], threads=0, **kw)
    with pytest.raises(ValueError, match="chunk"):
        simulate(case118, noise, [0], chunk=0, **kw)


def test_the_automatic_block_is_at_most_64_columns_of_one_size():
    # 64 columns: shorter blocks ran slower on both machines measured (_blocking's docs)
    assert block_size(64) == 64
    assert block_size(65) == 40  # 40 + 25, not 64 + 1
    assert block_size(100) == 56  # 56 + 44, not 64 + 36
    assert block_size(130) == 48  # 48 + 48 + 34, not 64 + 64 + 2
    assert block_size(64, threads=2) == 32  # a block per thread
    assert block_size(3) == 3
    assert column_ranges(64, 16, 2) == [(0, 32), (32, 64)]
    assert column_ranges(10, 4, 4) == [(0, 4), (4, 8), (8, 10)]
    result = doctest.testmod(_blocking)
    assert result.attempted >= 7 and result.failed == 0


@pytest.mark.parametrize("scheme", ["rk4", "ros34pw2"])
def test_threads_write_no_shared_memory(case118, scheme):
    # Each thread advances its realisations in arrays of its own: threads that wrote
    # disjoint columns of the same rows (neighbouring cache lines) ran at 0.22-1.24x one
    # thread, from run to run, on an AMD EPYC; separate arrays at 1.49-1.75x.
    from gridnoise.dynamics._simulate import _kernel, _resolve, _ThreadedKernel

    noise = LevyNoise(sigma=0.02, skewness=-0.5, kurtosis=2.0, tau0=0.5)
    job = _resolve(
        case118,
        noise,
        [0, 7],
        dt=0.01,
        duration=1.0,
        burn_in=0.0,
        realisations=20,
        seed=5,
        dynamics="nonlinear",
        scheme=scheme,
        sample_every=1,
        observe=None,
        chunk=None,
        threads=2,
        noise_substeps=1,
        observables=("frequency", "flow"),
    )
    kernel = _kernel(job, n_slots=4, batch=2)
    assert isinstance(kernel, _ThreadedKernel)
    assert kernel.ranges == [(0, 16), (16, 20)]
    one, two = kernel.parts
    assert (one.job.n_real, two.job.n_real) == (16, 4)

    def written(part):
        obs = [a for a in part.obs[3:7] if not isinstance(a, tuple)] + list(part.obs[5])
        return [part.d, part.w, part.buf, part.moments, *part.work, *obs]

    for a in written(one):
        assert not any(np.shares_memory(a, b) for b in written(two))
