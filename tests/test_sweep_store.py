"""Sweeps on a real local dask cluster into real Zarr stores.

What is checked: the store's skeleton exists and opens before any job ends; a
failing job is recorded with its message and the sweep goes on; a rerun
computes only the jobs not done (counted by the files the jobs leave); another
configuration is refused, ``overwrite`` restarts; the stored bits do not depend
on batching, window or chunking; the lock refuses a live owner and takes over
a dead one; the store opens in plain xarray.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import sweep
from sweep import (
    StoreLockedError,
    StoreMismatchError,
    TqdmProgress,
    read_runs,
    summarize_store,
)
from sweep.testing import (
    EXAMPLE_DEPENDS_ON,
    assert_stores_equal,
    example_job,
    example_space,
    example_template,
    example_weight,
    run_example,
    trivial_job,
)

REPO = Path(sweep.__file__).resolve().parents[1]
ATTRS = {"config": "name: example\nseed: 2024\n", "title": "example sweep"}
N_JOBS = example_space().size  # 24
LABEL_Y = 1  # position of label "y"


def _run(store, address, job_fn=example_job, **kwargs):
    return run_example(store, job_fn, attrs=ATTRS, scheduler=address, **kwargs)


@pytest.fixture(scope="module")
def reference(address, tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "reference.zarr"
    result = _run(path, address)
    assert result.ok and result.computed == N_JOBS
    return path


def _executions(log_dir: Path) -> list[tuple[int, ...]]:
    """Indices of the jobs executed (one file per execution, named by spawn key)."""
    return sorted(
        tuple(int(i) for i in p.name.split(".")[0].split("-")[1:]) for p in log_dir.iterdir()
    )


def test_skeleton_opens_before_any_job_with_labelled_coordinates(address, tmp_path):
    path = tmp_path / "s.zarr"
    seen = []

    def progress(done, failed, total):
        if not seen:  # first call: store created, no job finished yet
            seen.append(xr.open_zarr(path).load())

    _run(path, address, progress=progress)
    ds = seen[0]
    assert dict(ds.sizes) == {"scale": 3, "label": 2, "n_pick": 2, "pick": 2, "item": 6}
    assert ds["scale"].attrs == {"units": "m", "long_name": "noise scale"}
    assert ds["label"].values.tolist() == ["x", "y"]
    assert ds["pick"].values.tolist() == [0, 1] and ds["pick"].attrs["nested"] == "true"
    assert ds["item"].values.tolist() == list(range(10, 16))
    assert ds["mean"].dims == ("scale", "label", "n_pick", "pick", "item")
    assert ds["picked"].dims == ("n_pick", "pick", "item")
    assert ds["mean"].attrs == {"units": "m", "long_name": "sample mean"}
    assert bool(np.isnan(ds["mean"]).all()) and not ds["done"].any()
    assert ds.attrs["config"] == ATTRS["config"] and ds.attrs["sweep_root_seed"] == 2024
    assert ds.attrs["sweep_config_fingerprint"] == "cfg-1"


def test_a_job_failed_with_partial_results_keeps_them(address, tmp_path):
    """JobFailed: the job is failed (its error's type and message recorded), and what it
    computed is written, over all dims and over the fewer dims it depends on."""
    path = tmp_path / "p.zarr"
    result = _run(path, address, job_fn=functools.partial(example_job, partial_label="y"))
    assert not result.ok and (result.done, result.failed) == (N_JOBS // 2, N_JOBS // 2)
    ds = xr.open_zarr(path).load()
    ref = ds.sel(label="x")
    y = ds.sel(label="y")
    assert bool(y.failed.all()) and not bool(y.done.any())
    assert set(y.error.values.ravel().tolist()) == {"ArithmeticError: label 'y' diverged"}
    np.testing.assert_array_equal(y["count"].values, ref["count"].values)  # kept
    assert bool(y["mean"].isnull().all())
    # `picked` depends on (n_pick, pick) only: the same whichever job wrote it
    assert ds["picked"].sum() > 0 and ds["picked"].dims == ("n_pick", "pick", "item")
    # a rerun recomputes the failed jobs only, and finds the same partial results
    again = _run(path, address, job_fn=functools.partial(example_job, partial_label="y"))
    assert again.computed == N_JOBS // 2
    np.testing.assert_array_equal(xr.open_zarr(path)["count"].values, ds["count"].values)


def test_failed_jobs_are_recorded_and_the_sweep_goes_on(address, tmp_path):
    path = tmp_path / "f.zarr"
    result = _run(path, address, job_fn=functools.partial(example_job, fail_label="y"))
    assert not result.ok and (result.done, result.failed) == (N_JOBS // 2, N_JOBS // 2)
    assert all(labels["label"] == "y" for labels, _ in result.errors)
    ds = xr.open_zarr(path).load()
    is_y = (ds["label"] == "y").broadcast_like(ds["done"])
    assert bool((ds["failed"] == is_y).all()) and bool((ds["done"] == ~is_y).all())
    assert set(ds["error"].values[ds["failed"].values].tolist()) == {
        "ValueError: label 'y' is refused"
    }
    assert set(ds["error"].values[ds["done"].values].tolist()) == {""}
    assert bool(np.isnan(ds["mean"].where(ds["failed"])).all())
    assert bool(np.isfinite(ds["mean"].where(ds["done"], 0.0)).all())
    text = str(summarize_store(path))
    assert f"{N_JOBS} total, 12 done, 12 failed, 0 pending" in text
    assert "scale (3) [m]: 0.5, 1.0, 2.0" in text and "ValueError: label 'y' is refused" in text
    assert "  config: |\n    name: example\n    seed: 2024" in text


def test_rerun_computes_only_the_jobs_not_done(address, reference, tmp_path):
    path, first, second, third = tmp_path / "r.zarr", *(tmp_path / n for n in "abc")
    for d in (first, second, third):
        d.mkdir()
    r1 = _run(
        path, address, job_fn=functools.partial(example_job, fail_label="y", log_dir=str(first))
    )
    assert len(_executions(first)) == N_JOBS and r1.failed == N_JOBS // 2
    r2 = _run(path, address, job_fn=functools.partial(example_job, log_dir=str(second)))
    ran = _executions(second)
    assert len(ran) == N_JOBS // 2 and all(index[1] == LABEL_Y for index in ran)
    assert (r2.skipped, r2.computed, r2.failed) == (N_JOBS // 2, N_JOBS // 2, 0) and r2.ok
    r3 = _run(path, address, job_fn=functools.partial(example_job, log_dir=str(third)))
    assert _executions(third) == [] and (r3.computed, r3.skipped) == (0, N_JOBS) and r3.ok
    assert_stores_equal(path, reference)
    assert [r["status"] for r in read_runs(path)] == ["finished", "finished"]


def test_another_config_is_refused_and_overwrite_restarts(address, reference, tmp_path):
    path, log_dir = tmp_path / "o.zarr", tmp_path / "log"
    log_dir.mkdir()
    _run(path, address, fingerprint="cfg-0")
    with pytest.raises(StoreMismatchError, match="config fingerprint 'cfg-0' in the store"):
        _run(path, address)
    with pytest.raises(StoreMismatchError, match="parameter space"):
        _run(path, address, fingerprint="cfg-0", space=example_space(scales=(0.5, 1.0)))
    with pytest.raises(StoreMismatchError, match="result template"):
        _run(
            path,
            address,
            fingerprint="cfg-0",
            template=example_template().drop_vars("count"),
            job_fn=example_job,
        )
    result = _run(
        path, address, job_fn=functools.partial(example_job, log_dir=str(log_dir)), overwrite=True
    )
    assert result.computed == N_JOBS and len(_executions(log_dir)) == N_JOBS
    assert_stores_equal(path, reference)


def test_a_directory_that_is_not_a_sweep_store_is_never_touched(address, tmp_path):
    path = tmp_path / "mine"
    path.mkdir()
    (path / "notes.txt").write_text("precious")
    for overwrite in (False, True):
        with pytest.raises(StoreMismatchError, match="not a sweep store"):
            _run(path, address, overwrite=overwrite)
    assert (path / "notes.txt").read_text() == "precious"


@pytest.mark.parametrize(
    "options",
    [
        {"batch_size": 1, "max_in_flight": 1},
        {"batch_size": 5, "max_in_flight": 2},
        {"jobs_per_chunk": 3, "flush_interval": 0.0},
    ],
)
def test_stored_bits_do_not_depend_on_scheduling(address, reference, tmp_path, options):
    path = tmp_path / "b.zarr"
    assert _run(path, address, **options).ok
    assert_stores_equal(path, reference)


def test_a_variable_breaking_its_declared_dependencies_fails_jobs(address, tmp_path):
    # `picked` must depend on (n_pick, pick) only; with `inconsistent` it also depends
    # on scale, so jobs disagreeing with the first writer of their cell fail
    result = _run(
        tmp_path / "i.zarr", address, job_fn=functools.partial(example_job, inconsistent=True)
    )
    assert result.failed >= 8 and result.done + result.failed == N_JOBS
    assert all("'picked' depends only on ['n_pick', 'pick']" in m for _, m in result.errors)


def _run_constant(path, address, **kwargs):
    job = functools.partial(example_job, constant=True, **kwargs.pop("job_kwargs", {}))
    return _run(
        path,
        address,
        job_fn=job,
        template=example_template(constant=True),
        depends_on={**EXAMPLE_DEPENDS_ON, "weight": ()},
        jobs_per_chunk=5,
        **kwargs,
    )


def test_a_variable_over_no_space_dimension_is_stored_once_and_survives_resume(
    address, reference, tmp_path
):
    # `weight` is the same in every job (like a grid's bus coordinates): declared to
    # depend on no space dimension, it is stored with its own dimensions only, written by
    # the first job, checked bitwise against every later one, and kept across a resume
    path = tmp_path / "c.zarr"
    first = _run_constant(path, address, job_kwargs={"fail_label": "y"})
    assert (first.done, first.failed) == (N_JOBS // 2, N_JOBS // 2)
    ds = xr.open_zarr(path)
    assert ds["weight"].dims == ("item",)
    np.testing.assert_array_equal(ds["weight"].values, example_weight())
    second = _run_constant(path, address)
    assert second.ok and second.computed == N_JOBS // 2
    ds = xr.open_zarr(path).load()
    assert ds["weight"].dims == ("item",) and ds["weight"].attrs["long_name"]
    np.testing.assert_array_equal(ds["weight"].values, example_weight())
    ref = xr.open_zarr(reference).load()
    for name in ref.data_vars:
        np.testing.assert_array_equal(ds[name].values, ref[name].values, err_msg=name)


def test_a_variable_over_no_space_dimension_that_differs_fails_jobs(address, tmp_path):
    result = _run_constant(tmp_path / "d.zarr", address, job_kwargs={"inconsistent": True})
    assert result.failed >= 8 and result.done + result.failed == N_JOBS
    assert any("'weight' depends only on []" in m for _, m in result.errors)


def test_a_result_not_matching_the_template_is_a_failed_job(address, tmp_path):
    result = _run(tmp_path / "t.zarr", address, job_fn=trivial_job)
    assert result.failed == N_JOBS
    assert result.errors[0][1].startswith("TemplateError: job result variables differ")


def test_stored_draws_are_the_space_draws_and_nested(reference):
    # `picked` over (n_pick, pick, item) marks the items of draw `pick`: n_pick of them,
    # the 1-item draw inside the 3-item one (nested random axis)
    ds = xr.open_zarr(reference).load()
    space = example_space()
    picked = ds["picked"].values
    for i_m, m in enumerate(space["n_pick"].values):
        for k in range(space["pick"].n_draws):
            expected = np.isin(np.arange(6), space.job((0, 0, i_m, k)).params["pick"])
            np.testing.assert_array_equal(picked[i_m, k], expected)
            assert picked[i_m, k].sum() == m
    assert bool((picked[0] <= picked[1]).all())


def test_run_records_go_to_the_sweep_group_not_the_dataset(reference):
    (record,) = read_runs(reference)
    assert record["status"] == "finished" and record["computed"] == N_JOBS
    assert sum(record["workers"].values()) == N_JOBS and record["job_seconds_total"] > 0
    ds = xr.open_zarr(reference)
    assert not any("wall" in k or "worker" in k for k in ds.attrs)


def test_store_opens_in_plain_xarray_without_sweep(reference):
    code = (
        "import sys, xarray; ds = xarray.open_zarr(sys.argv[1]).load(); "
        "assert not [m for m in sys.modules if m.split('.')[0] in ('sweep', 'gridnoise')]; "
        "print(int(ds['done'].sum()), float(ds['mean'].sum()))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(reference)],
        capture_output=True,
        text=True,
        check=True,
        cwd="/",
    )
    done, total = out.stdout.split()
    ds = xr.open_zarr(reference)
    assert int(done) == N_JOBS and float(total) == float(ds["mean"].sum())


def test_lock_refuses_a_live_owner_and_takes_over_a_dead_ones(address, reference, tmp_path):
    path = tmp_path / "l.zarr"
    code = (
        "import sys, time; from sweep._lock import StoreLock; "
        "StoreLock(sys.argv[1]).acquire(); print('locked', flush=True); time.sleep(60)"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    with subprocess.Popen(
        [sys.executable, "-c", code, str(path)], stdout=subprocess.PIPE, text=True, env=env
    ) as holder:
        try:
            assert holder.stdout.readline().strip() == "locked"
            with pytest.raises(StoreLockedError, match=f"in use by pid {holder.pid}"):
                _run(path, address)
        finally:
            holder.send_signal(signal.SIGKILL)
            holder.wait()
    lock = path.with_name(path.name + ".lock")
    assert json.loads(lock.read_text())["pid"] == holder.pid  # left behind by SIGKILL
    assert _run(path, address).ok
    assert not lock.exists()
    assert_stores_equal(path, reference)


def test_tqdm_progress_bar_counts_jobs(address, tmp_path, capsys):
    bar = TqdmProgress(desc="sweep", file=sys.stderr, mininterval=0)
    _run(
        tmp_path / "p.zarr",
        address,
        progress=bar,
        job_fn=functools.partial(example_job, fail_label="y"),
    )
    err = capsys.readouterr().err
    assert "sweep: 100%" in err and f"{N_JOBS}/{N_JOBS}" in err and "failed=12" in err
