"""Store layout: template validation, chunking, checking of job results.

What is checked: chunks are contiguous C-order blocks of at most the budget of
jobs (so a sweep fills chunk after chunk), templates that cannot be stored are
refused with the offending name, and job results are cast, transposed or
refused against the template.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given
from hypothesis import strategies as st

from sweep import TemplateError, choose_chunks, extract_result, make_schema
from sweep.testing import (
    EXAMPLE_DEPENDS_ON,
    assert_job_result_matches_template,
    example_job,
    example_space,
    example_template,
)

DIMS = ("scale", "label", "n_pick", "pick")


@given(st.lists(st.integers(1, 12), min_size=1, max_size=4), st.integers(1, 300), st.data())
def test_chunks_are_contiguous_blocks_within_budget(shape, budget, data):
    chunks = choose_chunks(shape, bytes_per_job=8, jobs_per_chunk=budget)
    assert all(1 <= c <= n for c, n in zip(chunks, shape, strict=True))
    assert math.prod(chunks) <= budget
    # every chunk is a contiguous run of flat (C-order) job positions
    cid = [data.draw(st.integers(0, -(-n // c) - 1)) for n, c in zip(shape, chunks, strict=True)]
    region = tuple(
        slice(i * c, min((i + 1) * c, n)) for i, c, n in zip(cid, chunks, shape, strict=True)
    )
    flat = np.arange(math.prod(shape)).reshape(shape)[region].ravel()
    np.testing.assert_array_equal(flat, np.arange(flat[0], flat[0] + flat.size))
    # and as large as the budget allows: one more row along the split dim would not fit
    split = next((d for d in range(len(shape)) if chunks[d] != shape[d]), None)
    if split is not None:
        assert (chunks[split] + 1) * math.prod(chunks[split + 1 :]) > budget


def test_default_chunks_hold_about_a_mebibyte_per_variable():
    # 118 float64 per job (944 B): 1 MiB holds 1110 jobs, i.e. whole 30 x 20 blocks
    # (600 jobs) but not two of them
    assert choose_chunks((4, 10, 30, 20), bytes_per_job=118 * 8) == (1, 1, 30, 20)
    assert choose_chunks((4, 10, 30, 2), bytes_per_job=118 * 8) == (1, 10, 30, 2)
    assert choose_chunks((100_000,), bytes_per_job=1) == (4096,)


def _template(**variables):
    return xr.Dataset(variables, coords={"item": np.arange(3)})


@pytest.mark.parametrize(
    "template, depends_on, message",
    [
        (xr.Dataset(), None, "no data variables"),
        (_template(x=("item", np.array(["a", "b", "c"]))), None, "dtype <U1"),
        (_template(scale=("item", np.zeros(3))), None, "clash"),
        (_template(done=("item", np.zeros(3))), None, "clash"),
        (_template(x=("scale", np.zeros(2))), None, "clash"),
        (_template(x=("item", np.zeros(3))), {"y": ("scale",)}, "not in the template"),
        (_template(x=("item", np.zeros(3))), {"x": ("tau",)}, "not space dimensions"),
    ],
)
def test_bad_templates_are_refused(template, depends_on, message):
    with pytest.raises(TemplateError, match=message):
        make_schema(template, DIMS, depends_on)


def test_schema_orders_subset_dims_like_the_space_and_picks_fill_values():
    schema = make_schema(example_template(), DIMS, {"picked": ("pick", "n_pick")})
    specs = {v.name: v for v in schema.variables}
    assert specs["picked"].space_dims == ("n_pick", "pick")
    assert specs["mean"].space_dims == DIMS and specs["mean"].dims == ("item",)
    assert np.isnan(specs["mean"].fill) and specs["count"].fill == 0
    assert specs["picked"].fill == np.False_


def test_example_job_matches_its_template():
    space = example_space()
    job = space.job((1, 0, 1, 1))
    assert_job_result_matches_template(
        example_job(job.params, job.seed), example_template(), EXAMPLE_DEPENDS_ON
    )


def test_results_are_cast_and_transposed_to_the_template():
    template = xr.Dataset({"a": (("u", "v"), np.zeros((2, 3))), "n": ((), np.int64(0))})
    schema = make_schema(template, DIMS)
    result = xr.Dataset(
        {"a": (("v", "u"), np.arange(6, dtype=np.float32).reshape(3, 2)), "n": ((), np.int32(4))}
    )
    arrays = extract_result(result, schema)
    assert arrays["a"].dtype == np.float64 and arrays["a"].shape == (2, 3)
    np.testing.assert_array_equal(arrays["a"], np.arange(6).reshape(3, 2).T)
    assert arrays["n"].dtype == np.int64 and arrays["n"].shape == ()
    assert extract_result({"a": np.ones((2, 3)), "n": 3}, schema)["n"] == 3


@pytest.mark.parametrize(
    "result, message",
    [
        (xr.Dataset({"a": ("item", np.zeros(3))}), "missing \\['b'\\]"),
        (
            xr.Dataset({"a": ("item", np.zeros(3)), "b": ((), 1.0), "c": ((), 1.0)}),
            "unexpected \\['c'\\]",
        ),
        (xr.Dataset({"a": ("node", np.zeros(3)), "b": ((), 1.0)}), "has dims \\('node',\\)"),
        (xr.Dataset({"a": ("item", np.zeros(4)), "b": ((), 1.0)}), "has shape \\(4,\\)"),
        (
            xr.Dataset({"a": ("item", np.zeros(3)), "b": ((), 1.0)}, coords={"item": [5, 6, 7]}),
            "coordinate 'item' differs",
        ),
        (xr.Dataset({"a": ("item", np.zeros(3)), "b": ((), 1.0 + 2.0j)}), "does not cast"),
        ([1, 2], "expected an xarray.Dataset"),
    ],
)
def test_mismatching_results_are_refused(result, message):
    template = xr.Dataset({"a": ("item", np.zeros(3)), "b": ((), 0.0)}, coords={"item": [0, 1, 2]})
    with pytest.raises(TemplateError, match=message):
        extract_result(result, make_schema(template, DIMS))
    with pytest.raises(AssertionError, match=message):
        assert_job_result_matches_template(result, template)


def test_tiny_chunks_are_sharded_and_a_killed_sweep_resumes_bit_for_bit(tmp_path):
    """Scalars of 100 jobs per chunk (800 B): several chunks to a file, none lost on resume."""
    from sweep import Axis, ParameterSpace, run_sweep
    from sweep.testing import assert_stores_equal, trivial_job, trivial_template

    space = ParameterSpace([Axis("a", list(range(20))), Axis("b", list(range(50)))], seed=5)
    whole, parts = tmp_path / "whole.zarr", tmp_path / "parts.zarr"
    run_sweep(space, trivial_job, whole, trivial_template(), workers=1, jobs_per_chunk=100)
    # the first half of the space, then the whole: chunks of a shard written at two times
    half = ParameterSpace([Axis("a", list(range(20))), Axis("b", list(range(50)))], seed=5)
    run_sweep(
        half, _first_half(trivial_job), parts, trivial_template(), workers=1, jobs_per_chunk=100
    )
    assert run_sweep(space, trivial_job, parts, trivial_template(), workers=1).computed == 500
    for store in (whole, parts):
        meta = xr.open_zarr(store)
        assert meta["value"].encoding["shards"] == (20, 50) and meta["value"].chunks == (
            (2,) * 10,
            (50,),
        )
        assert (
            len([p for p in (store / "value").rglob("*") if p.is_file() and p.name != "zarr.json"])
            == 1
        )
    assert_stores_equal(parts, whole)


class _first_half:
    """A job function that fails on the second half of the flat positions (a 'killed' run)."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, params, seed):
        if params["a"] >= 10:
            raise RuntimeError("not this time")
        return self.fn(params, seed)
