"""Sweeps across real processes: external scheduler and workers, killed workers, killed clients.

What is checked: a sweep through `dask scheduler` + two `dask worker` processes
gives the same bits as a LocalCluster run and a single-worker run; a worker
killed with SIGKILL mid-sweep loses jobs that are rerun elsewhere, and the
store equals an undisturbed run's; a client killed (SIGKILL, SIGINT, SIGTERM)
mid-sweep leaves a store that opens and holds every flushed job, and a rerun
computes exactly the jobs not done and ends equal to an undisturbed run.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import zarr
from distributed import Client

import sweep
from sweep import read_runs
from sweep.testing import (
    assert_stores_equal,
    example_job,
    example_space,
    run_example,
)

REPO = Path(sweep.__file__).resolve().parents[1]
ATTRS = {"config": "name: example\n"}
N_JOBS = example_space().size
ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])),
}


def _run(store, job_fn=example_job, **kwargs):
    return run_example(store, job_fn, attrs=ATTRS, **kwargs)


def _executions(log_dir: Path) -> list[tuple[int, ...]]:
    """Indices of the jobs executed (one file per execution, named by spawn key)."""
    return sorted(
        tuple(int(i) for i in p.name.split(".")[0].split("-")[1:]) for p in log_dir.iterdir()
    )


def _log_dir(tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    path.mkdir()
    return path


@pytest.fixture(scope="module")
def reference(address, tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "reference.zarr"
    assert _run(path, scheduler=address).ok
    return path


@pytest.fixture
def external(tmp_path):
    """`dask scheduler` and two `dask worker --nthreads 1` processes on loopback."""
    dask = str(Path(sys.executable).with_name("dask"))
    scheduler_file = tmp_path / "scheduler.json"
    procs = []

    def start(*args):
        procs.append(
            subprocess.Popen(
                [dask, *args],
                cwd=tmp_path,
                env=ENV,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )

    try:
        start(
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(scheduler_file),
        )
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        for name in ("w0", "w1"):
            start(
                "worker",
                address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--name",
                name,
            )
        with Client(address) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:  # workers first, so that they do not wait for a vanished scheduler
        for proc in reversed(procs):
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def test_external_scheduler_local_cluster_and_one_worker_give_the_same_bits(
    external, reference, tmp_path
):
    # `reference` ran on a two-worker LocalCluster; `workers=1` starts its own LocalCluster
    result = _run(tmp_path / "ext.zarr", scheduler=external)
    assert result.ok
    (record,) = read_runs(tmp_path / "ext.zarr")
    assert set(record["workers"]) == {"w0", "w1"}  # both external workers took jobs
    assert _run(tmp_path / "one.zarr", workers=1).ok
    (record,) = read_runs(tmp_path / "one.zarr")
    assert len(record["workers"]) == 1
    assert_stores_equal(tmp_path / "ext.zarr", reference)
    assert_stores_equal(tmp_path / "ext.zarr", tmp_path / "one.zarr")


def test_a_worker_killed_mid_sweep_loses_nothing(address, reference, tmp_path):
    log_dir = _log_dir(tmp_path, "log")
    with Client(address) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def progress(done, failed, total):
        # a job has just finished, maybe on the victim, which may not have started its
        # next one yet: kill it half a job later, when both workers are mid-job (a kill
        # between two jobs left nothing to run again: 24 executions, seen once in CI)
        if done >= 4 and not killed:
            threading.Timer(0.1, os.kill, (pids[0], signal.SIGKILL)).start()
            killed.append(pids[0])

    job = functools.partial(example_job, sleep=0.2, log_dir=str(log_dir))
    result = _run(tmp_path / "k.zarr", job, scheduler=address, progress=progress, batch_size=1)
    assert killed and result.ok and result.done == N_JOBS
    executions = _executions(log_dir)
    # the job running on the killed worker started (left its file) and ran again elsewhere
    assert len(executions) > N_JOBS and set(executions) == set(np.ndindex(example_space().shape))
    assert_stores_equal(tmp_path / "k.zarr", reference)


CLIENT = """
import functools, json, sys
from sweep import run_sweep
from sweep.testing import EXAMPLE_DEPENDS_ON, example_job, example_space, example_template
address, store, log_dir, attrs = sys.argv[1:5]
run_sweep(example_space(), functools.partial(example_job, sleep=0.2, log_dir=log_dir), store,
          example_template(), attrs=json.loads(attrs), fingerprint="cfg-1",
          depends_on=EXAMPLE_DEPENDS_ON, scheduler=address, batch_size=1, jobs_per_chunk=4,
          flush_interval=0.1)
"""


#: The same client, killed (SIGKILL) by itself in the flush after its eighth job: after
#: the data chunks, before the masks -- the moment a signal from outside can also hit.
CLIENT_DIES_BEFORE_MASKS = (
    """
import os, signal
from sweep import _writer

class _Die:
    def __setitem__(self, key, value):
        os.kill(os.getpid(), signal.SIGKILL)

_flush = _writer.StoreWriter.flush

def flush(self):
    if self.n_done >= 8:
        self._arrays["failed"] = _Die()
    _flush(self)

_writer.StoreWriter.flush = flush
"""
    + CLIENT
)


def _flushed_done(store: Path) -> int:
    try:
        return int(np.asarray(zarr.open_array(str(store / "done"), mode="r")[...]).sum())
    except (FileNotFoundError, zarr.errors.BaseZarrError, KeyError, ValueError):
        return 0


@pytest.mark.parametrize(
    "signum", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM], ids=["SIGKILL", "SIGINT", "SIGTERM"]
)
def test_a_client_killed_mid_sweep_leaves_a_resumable_store(address, reference, tmp_path, signum):
    store, log_dir = tmp_path / "c.zarr", _log_dir(tmp_path, "log")
    script = tmp_path / "client.py"
    script.write_text(CLIENT)
    args = [sys.executable, str(script), address, str(store), str(log_dir), json.dumps(ATTRS)]
    with subprocess.Popen(args, cwd=tmp_path, env=ENV, stderr=subprocess.PIPE, text=True) as proc:
        deadline = time.monotonic() + 120
        while _flushed_done(store) < 8 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
    assert proc.returncode != 0, stderr

    ds = xr.open_zarr(store).load()  # opens; holds every flushed job
    done = ds["done"].values
    assert 8 <= done.sum() < N_JOBS
    assert bool(np.isfinite(ds["mean"].values[done]).all())
    ref = xr.open_zarr(reference).load()
    np.testing.assert_array_equal(ds["mean"].values[done], ref["mean"].values[done])
    # A flush writes the data chunks first and the masks last: a client killed between the
    # two (SIGKILL: no exit flush) leaves the data of jobs not yet marked done, which the
    # rerun below recomputes. What is promised is the converse: every job marked done has
    # its data. A caught signal flushes data and masks, so no job is left half-recorded.
    mean, expected = ds["mean"].values[~done], ref["mean"].values[~done]
    written = ~np.isnan(mean)
    if signum != signal.SIGKILL:
        assert not written.any()
    np.testing.assert_array_equal(mean[written], expected[written])  # the job's own values
    lock = store.with_name(store.name + ".lock")
    runs = read_runs(store)
    if signum == signal.SIGKILL:
        assert lock.exists() and runs[-1]["status"] == "running"  # nothing ran at exit
    else:
        assert not lock.exists() and runs[-1]["status"] == "interrupted"

    rerun_log = _log_dir(tmp_path, "rerun")
    result = _run(store, functools.partial(example_job, log_dir=str(rerun_log)), scheduler=address)
    missing = sorted(map(tuple, np.argwhere(~done).tolist()))
    assert _executions(rerun_log) == missing
    assert result.ok and result.computed == len(missing) and result.skipped == done.sum()
    assert_stores_equal(store, reference)


def test_a_client_killed_between_data_and_masks_leaves_data_the_rerun_recomputes(
    address, reference, tmp_path
):
    store, log_dir = tmp_path / "k.zarr", _log_dir(tmp_path, "log")
    script = tmp_path / "client.py"
    script.write_text(CLIENT_DIES_BEFORE_MASKS)
    args = [sys.executable, str(script), address, str(store), str(log_dir), json.dumps(ATTRS)]
    proc = subprocess.run(args, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=600)
    assert proc.returncode == -signal.SIGKILL, proc.stderr

    ds = xr.open_zarr(store).load()
    done, ref = ds["done"].values, xr.open_zarr(reference).load()
    written = ~np.isnan(ds["mean"].values[~done])
    assert written.any()  # data on disk of jobs the masks do not mark done yet
    np.testing.assert_array_equal(
        ds["mean"].values[~done][written], ref["mean"].values[~done][written]
    )
    np.testing.assert_array_equal(ds["mean"].values[done], ref["mean"].values[done])
    rerun_log = _log_dir(tmp_path, "rerun")
    result = _run(store, functools.partial(example_job, log_dir=str(rerun_log)), scheduler=address)
    assert _executions(rerun_log) == sorted(map(tuple, np.argwhere(~done).tolist()))
    assert result.ok and result.computed == int((~done).sum())
    assert_stores_equal(store, reference)
