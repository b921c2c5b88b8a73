"""Sweep stores as xarray users handle them: masks by ``done``, the messages a coordinate,
stores of the earlier layout opened and resumed.

Real sweeps of the engine's example job (``sweep.testing``) on a real local dask cluster;
half the jobs (label ``y``) fail, so the masks have something to mask.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
import xarray as xr
import zarr

from sweep import StoreMismatchError, open_store
from sweep._store import quiet_zarr
from sweep.testing import example_job, example_space, example_template, run_example

N_JOBS = example_space().size  # 24
FAILING = functools.partial(example_job, fail_label="y")


def _run(store, address, **kwargs):
    kwargs.setdefault("job_fn", FAILING)
    return run_example(store, scheduler=address, **kwargs)


@pytest.fixture(scope="module")
def half_failed(address, tmp_path_factory):
    path = tmp_path_factory.mktemp("masks") / "half.zarr"
    result = _run(path, address)
    assert (result.done, result.failed) == (N_JOBS // 2, N_JOBS // 2)
    return path


def _as_earlier_layout(store) -> None:
    """Rewrite a store's metadata as stores were written while ``error`` was a data
    variable: no variable names it in its ``coordinates`` attribute."""
    with quiet_zarr():
        _drop_error_coordinate(zarr.open_group(str(store), mode="r+"))
        zarr.consolidate_metadata(str(store))


def _drop_error_coordinate(root: zarr.Group) -> None:
    for _, array in root.arrays():
        names = array.attrs.get("coordinates", "").split()
        if "error" in names:
            rest = " ".join(n for n in names if n != "error")
            if rest:
                array.attrs["coordinates"] = rest
            else:
                del array.attrs["coordinates"]


def test_where_done_masks_the_numbers_and_keeps_the_messages(half_failed):
    ds = xr.open_zarr(half_failed)  # plain xarray, no sweep import needed to read it
    assert "error" in ds.coords and "error" not in ds.data_vars
    masked = ds.where(ds.done)
    assert bool(masked["mean"].sel(label="y").isnull().all())
    assert bool(masked["mean"].sel(label="x").notnull().all())
    errors = masked.error.sel(label="y").values.ravel().tolist()
    assert set(errors) == {"ValueError: label 'y' is refused"}
    kept = ds.where(ds.done.compute(), drop=True)
    assert kept.label.values.tolist() == ["x"] and set(kept.error.values.ravel()) == {""}


def test_open_store_drops_the_jobs_not_done(half_failed):
    ds = open_store(half_failed)
    kept = ds.where(ds.done, drop=True)  # lazily read masks make xarray's drop fail
    assert kept.label.values.tolist() == ["x"]
    np.testing.assert_array_equal(
        kept["mean"].values, xr.open_zarr(half_failed)["mean"].sel(label=["x"]).values
    )


def test_stores_of_the_earlier_layout_mask_through_open_store(half_failed, tmp_path):
    import shutil

    old = tmp_path / "old.zarr"
    shutil.copytree(half_failed, old)
    _as_earlier_layout(old)
    plain = xr.open_zarr(old)
    assert "error" in plain.data_vars  # what stores of the earlier layout hold
    with pytest.raises(TypeError):  # numpy's DTypePromotionError: NaN into strings
        plain.where(plain.done)
    ds = open_store(old)
    assert "error" in ds.coords
    masked = ds.where(ds.done, drop=True)
    assert masked.label.values.tolist() == ["x"] and bool(masked["mean"].notnull().all())


def test_a_store_whose_variables_were_described_otherwise_resumes(address, tmp_path):
    """Units and long names are descriptions: a store written with other wording (an
    earlier version's) resumes, computing only its missing jobs; another dtype does not."""
    path = tmp_path / "worded.zarr"
    earlier = example_template()
    earlier["mean"].attrs.update(units="pu", long_name="sample mean (older wording)")
    assert _run(path, address, template=earlier).failed == N_JOBS // 2
    again = _run(path, address, job_fn=example_job)  # today's template
    assert again.ok and (again.computed, again.skipped) == (N_JOBS // 2, N_JOBS // 2)
    stored = json.loads((path / "mean" / "zarr.json").read_text())["attributes"]
    assert stored["units"] == "pu"  # as it was written
    other = example_template()
    other["spread"] = other["spread"].astype(np.float64)
    with pytest.raises(StoreMismatchError, match="result template"):
        _run(path, address, template=other)


def test_the_messages_along_the_only_axis_name_no_entry():
    """In a one-axis sweep (a disturbance store) ``error`` is a string coordinate along
    the axis alone: the jobs' messages are not names that select (a StringDType crashed)."""
    from sweep._labels import with_label_indexes

    messages = np.array(["", "b failed"], dtype=np.dtypes.StringDType())
    ds = xr.Dataset(
        {"x": ("p", [1.0, 2.0])},
        coords={"p": ["a(k=1)", "b"], "kind": ("p", ["a", "b"]), "error": ("p", messages)},
    )
    ds = with_label_indexes(ds)
    assert float(ds.x.sel(p="a")) == 1.0 and float(ds.x.sel(p="b")) == 2.0
    with pytest.raises(KeyError):
        ds.sel(p="b failed")


def test_label_index_doctests():
    import doctest

    from sweep import _labels

    result = doctest.testmod(_labels)
    assert result.attempted > 0 and result.failed == 0
