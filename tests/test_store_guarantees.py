"""What the store guarantees: nothing outside a store is touched, one writer per store
(whatever its name), every job marked done has readable data, jobs past their limits fail.

Real stores on disk, real dask.distributed workers and real processes (the lock holder,
the ``gridnoise`` CLI).
"""

from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import psutil
import pytest
import xarray as xr
import zarr

import sweep
from gridnoise.config import ConfigError, parse_config
from sweep import JobLimits, StoreLockedError, StoreMismatchError, summarize_store
from sweep._integrity import verify_store
from sweep.testing import (
    assert_stores_equal,
    example_job,
    example_space,
    run_example,
)

REPO = Path(sweep.__file__).resolve().parents[1]
N_JOBS = example_space().size  # 24
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
QUICK = textwrap.dedent("""\
    name: quick
    seed: 7
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1, 2], placements: 1}
    simulation: false
    """)


def _run(store, address, **kwargs):
    return run_example(store, kwargs.pop("job_fn", example_job), scheduler=address, **kwargs)


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gridnoise", *args],
        capture_output=True,
        text=True,
        env=ENV,
        cwd=cwd,
        timeout=600,
    )


@pytest.fixture(scope="module")
def reference(address, tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "reference.zarr"
    assert _run(path, address).ok
    return path


# ---------------------------------------------------------------------------- item 1


def test_a_folder_with_partial_files_is_refused_and_left_as_it_was(tmp_path):
    """The reproduction: ``-o x`` on a user's folder holding ``*.partial`` files."""
    x = tmp_path / "x"
    (x / "sub").mkdir(parents=True)
    (x / "a.partial").write_text("mine")
    (x / "sub" / "b.partial").write_text("mine too")
    (tmp_path / ".x.creating-notours").mkdir()
    cfg = tmp_path / "c.yaml"
    cfg.write_text(QUICK)
    out = _cli("run", str(cfg), "-o", str(x), "--workers", "1", "--no-progress", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gridnoise: error: ")
    assert "is not a sweep store; nothing was changed" in lines[0]
    assert (x / "a.partial").read_text() == "mine"
    assert (x / "sub" / "b.partial").read_text() == "mine too"
    assert (tmp_path / ".x.creating-notours").is_dir()
    assert sorted(p.name for p in x.rglob("*")) == ["a.partial", "b.partial", "sub"]


def test_resume_removes_only_zarr_temporaries_inside_the_store(address, reference, tmp_path):
    path = tmp_path / "d.zarr"
    assert _run(path, address).ok
    temp = path / "mean" / "c" / "0" / f"0.{'ab' * 16}.partial"  # as zarr names them
    temp.parent.mkdir(parents=True, exist_ok=True)
    temp.write_bytes(b"half a chunk")
    user = path / "notes.partial"
    user.write_text("not zarr's")
    stale = tmp_path / ".d.zarr.creating-0123abcd"  # a killed create_store's temporary
    stale.mkdir()
    assert _run(path, address).ok
    assert not temp.exists() and not stale.exists()
    assert user.read_text() == "not zarr's"
    assert_stores_equal(path, reference)


def test_a_file_is_refused_with_or_without_overwrite(address, tmp_path):
    path = tmp_path / "f.zarr"
    path.write_text("precious")
    for overwrite in (False, True):
        with pytest.raises(StoreMismatchError, match="is a file, not a sweep store"):
            _run(path, address, overwrite=overwrite)
    assert path.read_text() == "precious"


# ---------------------------------------------------------------------------- item 5


@contextmanager
def _lock_held(store: Path) -> Iterator[subprocess.Popen]:
    """A real process holding the lock of ``store`` until the block ends (then SIGKILLed)."""
    code = (
        "import sys, time; from sweep._driver import store_path; from sweep._lock import "
        "StoreLock; StoreLock(store_path(sys.argv[1])).acquire(); print('locked', flush=True); "
        "time.sleep(120)"
    )
    with subprocess.Popen(
        [sys.executable, "-c", code, str(store)], stdout=subprocess.PIPE, text=True, env=ENV
    ) as holder:
        try:
            assert holder.stdout.readline().strip() == "locked"
            yield holder
        finally:
            holder.kill()
            holder.wait()


def test_the_lock_holds_through_a_symbolic_link(address, tmp_path):
    real = tmp_path / "a.zarr"
    assert _run(real, address).ok
    link = tmp_path / "b.zarr"
    link.symlink_to(real)
    with _lock_held(link) as holder:
        with pytest.raises(StoreLockedError, match=f"in use by pid {holder.pid} on "):
            _run(real, address)
        with pytest.raises(StoreLockedError, match=f"in use by pid {holder.pid} on "):
            _run(link, address)
    assert _run(link, address).ok  # the dead holder's lock is taken over


def test_a_locked_store_is_one_line_and_exit_2_naming_the_holder(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(QUICK)
    store = tmp_path / "q.zarr"
    with _lock_held(store) as holder:
        out = _cli(
            "run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress", cwd=tmp_path
        )
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gridnoise: error: store ")
    assert f"in use by pid {holder.pid} on {os.uname().nodename} since 20" in lines[0]
    assert not store.exists()


# ---------------------------------------------------------------------------- item 4


def _executions(log_dir: Path) -> list[tuple[int, ...]]:
    """Indices of the jobs executed (one file per execution, named by spawn key)."""
    return sorted(
        tuple(int(i) for i in p.name.split(".")[0].split("-")[1:]) for p in log_dir.iterdir()
    )


@pytest.fixture
def chunked(address, tmp_path, monkeypatch):
    """A finished store of 12 chunks of 2 jobs (along ``pick``), one file per chunk (these
    tests damage single chunks; tiny chunks are otherwise sharded), and a log folder."""
    monkeypatch.setattr(sweep._layout, "MIN_FILE_BYTES", 0)
    path = tmp_path / "c.zarr"
    assert _run(path, address, jobs_per_chunk=3).ok
    log = tmp_path / "log"
    log.mkdir()
    return path, log


def _rerun(path, address, log):
    return _run(path, address, job_fn=functools.partial(example_job, log_dir=str(log)))


def test_chunks_are_checksummed(chunked):
    path, _ = chunked
    meta = json.loads((path / "mean" / "zarr.json").read_text())
    assert {"name": "zstd", "configuration": {"level": 0, "checksum": True}} in meta["codecs"]


def test_a_damaged_shard_recomputes_the_jobs_it_holds(address, reference, tmp_path):
    """Tiny chunks share a shard file, checksummed inside; a damaged shard loses them all."""
    path, log = tmp_path / "s.zarr", tmp_path / "log"
    log.mkdir()
    assert _run(path, address, jobs_per_chunk=3).ok
    (codec,) = json.loads((path / "mean" / "zarr.json").read_text())["codecs"]
    assert codec["name"] == "sharding_indexed"
    zstd = {"name": "zstd", "configuration": {"level": 0, "checksum": True}}
    assert zstd in codec["configuration"]["codecs"]
    (shard,) = [p for p in (path / "mean" / "c").rglob("*") if p.is_file()]  # the whole array
    shard.write_bytes(shard.read_bytes()[:-8])
    result = _rerun(path, address, log)
    assert result.ok and (result.computed, result.repaired) == (N_JOBS, N_JOBS)
    assert len(_executions(log)) == N_JOBS
    assert_stores_equal(path, reference)


@pytest.mark.parametrize("damage", ["delete", "truncate", "flip one byte"])
def test_a_damaged_chunk_is_named_by_show_and_recomputed_on_resume(
    address, reference, chunked, damage
):
    path, log = chunked
    chunk = path / "mean" / "c" / "1" / "0" / "1" / "0" / "0"  # jobs (1, 0, 1, 0..1)
    data = chunk.read_bytes()
    if damage == "delete":
        chunk.unlink()
    elif damage == "truncate":
        chunk.write_bytes(data[: len(data) // 2])
    else:
        chunk.write_bytes(data[:-5] + bytes([data[-5] ^ 0x01]) + data[-4:])
    text = str(summarize_store(path))
    assert "mean/c/1/0/1/0/0: " + ("missing" if damage == "delete" else "unreadable") in text
    assert "1 bad chunks, 0 jobs marked done without data; 2 jobs to recompute" in text
    result = _rerun(path, address, log)
    assert _executions(log) == [(1, 0, 1, 0), (1, 0, 1, 1)]
    assert result.ok and (result.computed, result.repaired) == (2, 2)
    assert "2 computed, 22 already done; 2 of them were done but damaged" in result.summary()
    assert_stores_equal(path, reference)
    assert "all present and readable" in str(summarize_store(path))


def test_a_damaged_chunk_of_a_variable_over_fewer_dims_recomputes_its_jobs(
    address, reference, chunked
):
    path, log = chunked
    (path / "picked" / "c" / "1" / "0" / "0").unlink()  # n_pick = 1, pick = 0..1
    _rerun(path, address, log)
    assert _executions(log) == [
        (s, lab, 1, p) for s in range(3) for lab in range(2) for p in range(2)
    ]
    assert_stores_equal(path, reference)


def test_done_forced_true_without_data_is_recomputed(address, reference, tmp_path):
    """A mask set without its data: the jobs' cells hold only fill values."""
    path, log = tmp_path / "k.zarr", tmp_path / "log"
    log.mkdir()
    result = _run(
        path, address, jobs_per_chunk=3, job_fn=functools.partial(example_job, fail_label="y")
    )
    assert result.failed == N_JOBS // 2
    group = zarr.open_group(str(path), mode="r+")
    group["done"][...] = True  # as if the masks had been written before the data
    group["failed"][...] = False
    check = verify_store(path)
    assert (check.unwritten, check.n_damaged, check.bad_chunks) == (N_JOBS // 2, N_JOBS // 2, ())
    _rerun(path, address, log)
    assert _executions(log) == [(s, 1, n, p) for s in range(3) for n in range(2) for p in range(2)]
    assert_stores_equal(path, reference)


def test_a_damaged_mask_chunk_is_rederived_from_the_verified_data(address, reference, chunked):
    """The jobs of a lost ``done`` chunk are judged by their data: on disk, readable, not
    all fill, no error message: done, and not run again."""
    path, log = chunked
    chunk = path / "done" / "c" / "2" / "1" / "0" / "0"
    chunk.write_bytes(chunk.read_bytes()[:3])
    check = verify_store(path)
    assert (check.corrected, check.n_damaged, bool(check.done.all())) == (2, 0, True)
    _rerun(path, address, log)
    assert _executions(log) == []
    assert_stores_equal(path, reference)
    assert verify_store(path).ok


def test_a_damaged_mask_chunk_over_lost_data_reruns_its_jobs(address, reference, chunked):
    path, log = chunked
    chunk = path / "done" / "c" / "2" / "1" / "0" / "0"
    chunk.write_bytes(chunk.read_bytes()[:3])
    (path / "mean" / "c" / "2" / "1" / "0" / "0" / "0").unlink()
    _rerun(path, address, log)
    assert _executions(log) == [(2, 1, 0, 0), (2, 1, 0, 1)]
    assert_stores_equal(path, reference)


def test_verification_reads_a_quickstart_sized_store_quickly(chunked):
    path, _ = chunked
    check = verify_store(path)
    assert check.ok and check.chunks_read > 12 * 3
    assert check.seconds < 2.0


def test_the_cli_names_a_corrupt_chunk_fails_the_report_and_repairs_on_resume(tmp_path):
    cfg, store = tmp_path / "c.yaml", tmp_path / "q.zarr"
    cfg.write_text(QUICK)
    run = ("run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress")
    assert _cli(*run, cwd=tmp_path).returncode == 0
    before = xr.open_zarr(store).load()
    chunk = next(p for p in sorted((store / "theory_kurtosis" / "c").rglob("*")) if p.is_file())
    chunk.write_bytes(chunk.read_bytes()[:-8])
    key = chunk.relative_to(store).as_posix()
    show = _cli("show", str(store), cwd=tmp_path)
    assert show.returncode == 0 and f"corrupt chunk {key}: unreadable" in show.stdout
    assert "jobs: 2 total, 0 done, 0 failed, 2 pending" in show.stdout
    report = _cli("report", str(store), "-o", str(tmp_path / "r"), cwd=tmp_path)
    assert report.returncode == 1
    assert "gridnoise: report incomplete" in report.stderr and "Traceback" not in report.stderr
    again = _cli(*run, cwd=tmp_path)
    assert again.returncode == 0
    assert "2 computed, 0 already done; 2 of them were done but damaged" in again.stdout
    xr.testing.assert_identical(xr.open_zarr(store).load(), before)
    assert _cli("report", str(store), "-o", str(tmp_path / "r"), cwd=tmp_path).returncode == 0


# ---------------------------------------------------------------------------- item 2


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.mark.parametrize(
    "runaway, limits, message",
    [
        (
            (2.0, "cpu"),
            JobLimits(job_seconds=1.5),
            r"JobLimitError: job stopped after 1\.\d+ s, past its limit job_seconds = 1.5 s",
        ),
        (
            (2.0, "memory"),
            JobLimits(job_memory=600 * 2**20),
            r"JobLimitError: job stopped at 0\.\d+ GiB of resident memory, past its limit "
            r"job_memory = 0.586 GiB",
        ),
    ],
    ids=["time", "memory"],
)
def test_a_job_past_its_limit_is_killed_recorded_failed_and_the_sweep_goes_on(
    address, reference, tmp_path, runaway, limits, message
):
    path, pids = tmp_path / "t.zarr", tmp_path / "pids"
    pids.mkdir()
    job = functools.partial(example_job, runaway=runaway, pid_dir=str(pids))
    result = _run(path, address, job_fn=job, limits=limits)  # returns: the runaways never end
    ds = xr.open_zarr(path).load()
    runaways = ds["scale"] == runaway[0]
    assert result.failed == N_JOBS // 3 and result.done == N_JOBS - N_JOBS // 3
    assert bool((ds["failed"] == runaways.broadcast_like(ds["failed"])).all())
    for text in ds["error"].values[ds["failed"].values].tolist():
        assert re.fullmatch(message, text), text
    # each message states where its job was stopped (past the limit, as its pattern says);
    # what stopping and replacing a job's process costs is measured in
    # benchmarks/job_limits.py, not asserted here (it depends on the machine's load)
    assert not any(_alive(int(p.name)) for p in pids.iterdir())  # the computation is gone
    names = ["mean", "spread", "picked"]
    good = ds[names].sel(scale=ds["scale"] != runaway[0])
    ref = xr.open_zarr(reference)[names].load().sel(scale=ds["scale"] != runaway[0])
    xr.testing.assert_equal(good, ref)  # same values, coords and dims (attrs: created)


def test_jobs_under_their_limits_give_the_same_bits(address, reference, tmp_path):
    path = tmp_path / "u.zarr"
    limits = JobLimits(job_seconds=600.0, job_memory_fraction=0.8)
    assert _run(path, address, limits=limits).ok
    assert_stores_equal(path, reference)


def test_a_job_whose_process_dies_is_recorded_failed(address, tmp_path):
    path = tmp_path / "x.zarr"
    result = _run(
        path,
        address,
        job_fn=functools.partial(example_job, runaway=(1.0, "exit")),
        limits=JobLimits(job_seconds=60.0),
    )
    assert result.failed == N_JOBS // 3
    assert "JobProcessError: the job's process died (exit code 7)" in result.errors[0][1]


@pytest.mark.slow  # 35 s; the engine's enforcement is tested above, the config's below
def test_the_cli_records_a_job_past_limits_job_seconds_and_exits_1(tmp_path):
    cfg, store = tmp_path / "c.yaml", tmp_path / "q.zarr"
    cfg.write_text(
        QUICK.replace(
            "sources: {n_sources: [1, 2], placements: 1}",
            "sources: {n_sources: [1], placements: 1}",
        ).replace(
            "simulation: false",
            # 7.1 s at the cost bound's 1e9 node-steps/s (accepted), ~30 s at a real rate
            "simulation: {dt: 0.01, duration: 3.0e+5, realisations: 2}\n"
            "limits: {job_seconds: 8, job_memory: 4 GiB}",
        )
    )
    out = _cli("run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress", cwd=tmp_path)
    assert out.returncode == 1, out.stderr  # the job failed: stopped at its limit, below
    assert "0/1 jobs done, 1 failed" in out.stdout
    (error,) = xr.open_zarr(store)["error"].values.ravel().tolist()
    stopped = re.fullmatch(
        r"JobLimitError: job stopped after (\d+\.\d) s, past its limit "
        r"limits\.job_seconds = 8 s",
        error,
    )
    assert stopped and float(stopped[1]) >= 8.0, error  # at its limit, not before
    record = sweep.read_runs(store)[-1]
    assert record["limits"]["job_seconds"] == 8.0
    assert record["limits"]["job_memory"] == 4 * 2**30


@pytest.mark.parametrize(
    "section, seconds, memory, fraction",
    [
        ("", 172_800.0, None, 0.8),
        ("limits: {job_seconds: 60, job_memory: 4 GiB}\n", 60.0, 4 * 2**30, None),
        ("limits: {job_memory: 500 MB}\n", 172_800.0, 500 * 10**6, None),
        ("limits: {job_memory: 25%}\n", 172_800.0, None, 0.25),
    ],
)
def test_the_limits_section_becomes_the_engines_limits(section, seconds, memory, fraction):
    limits = parse_config(QUICK + section).limits.job_limits()
    assert (limits.job_seconds, limits.job_memory, limits.job_memory_fraction) == (
        seconds,
        memory,
        fraction,
    )
    assert limits.names == ("limits.job_seconds", "limits.job_memory")


@pytest.mark.parametrize(
    "section, message",
    [
        ("limits: {job_seconds: 0}", "limits.job_seconds: Input should be greater than 0"),
        ("limits: {job_memory: 4}", "limits.job_memory: give a size with its unit"),
        ("limits: {job_memory: 150%}", "limits.job_memory: give a size with its unit"),
        ("limits: {job_memory: 4 parsecs}", "limits.job_memory: give a size with its unit"),
        ("limits: {wall: 3}", "limits.wall: unknown key"),
    ],
)
def test_a_bad_limits_section_is_one_line_naming_the_key(section, message):
    with pytest.raises(ConfigError) as info:
        parse_config(QUICK + section + "\n")
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_job_holding_the_gil_dies_with_its_worker(tmp_path):
    # a job's child process watches its parent from a thread, which cannot run while
    # the job holds the GIL (a long LAPACK call through scipy ran on for minutes after
    # its worker died); the parent-death signal stops it at once
    script = textwrap.dedent(
        """
        import functools, sys, cloudpickle
        import numpy as np
        from sweep._limits import _Child
        from sweep.testing import example_job
        child = _Child()
        job = functools.partial(example_job, runaway=(1.0, "gil"))
        child.send.send_bytes(
            cloudpickle.dumps((job, None, {"scale": 1.0}, np.random.SeedSequence(1)))
        )
        assert child.recv.recv_bytes() == b"started"
        print(child.proc.pid, flush=True)
        sys.stdin.read()
        """
    )
    with subprocess.Popen(
        [sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    ) as parent:
        pid = int(parent.stdout.readline())
        time.sleep(0.5)  # the job is in its regex
        assert _alive(pid)
        parent.kill()
    deadline = time.monotonic() + 10.0
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(pid)
