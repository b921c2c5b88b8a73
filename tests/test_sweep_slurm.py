"""Sweeps on a real SLURM: sbatch jobs running dask workers through dask-jobqueue.

The session fixture ``slurm`` starts a single-node SLURM on this machine with
``tests/cluster/slurm.sh`` (installing Debian's slurm-wlm and munge when missing) and stops
it at the end. In CI (``CI=true``) a SLURM that does not come up fails these tests; elsewhere
a missing SLURM skips them, saying how to get one.

What is checked, each time through ``gridnoise run`` with a ``cluster:`` section and the
store compared bitwise (every data variable) with the same config run on a LocalCluster:
two batch jobs finish the sweep; a job cancelled with scancel and one that hits its walltime
are replaced and nothing is lost or duplicated; a store moves from a local run to SLURM and
back; ``cluster.adapt`` grows the number of batch jobs with the queue and shrinks it when
the queue is empty. The cancellation and the move between placements take 3-4 minutes
each and are marked ``slow`` (``pytest -m slow``); the default suite moves stores between
placements without SLURM (``tests/test_sweep_placement.py``).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
import zarr

from sweep import read_runs
from sweep.testing import assert_stores_equal

pytest.importorskip("dask_jobqueue")

SCRIPT = Path(__file__).parent / "cluster" / "slurm.sh"
CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
HOWTO = (
    "no SLURM here: as root, `tests/cluster/slurm.sh start DIR` installs slurm-wlm and "
    "munge (apt-get) and starts a single-node SLURM; in CI (CI=true) these tests run"
)

#: 32 jobs of ~0.1 s on case118 (a few seconds on two workers).
SMALL = textwrap.dedent("""\
    name: slurmtest
    seed: 11
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5, 1.0]}
    sources: {n_sources: [1, 2], placements: 8}
    simulation: {dt: 0.01, duration: 20.0, burn_in: 5.0, realisations: 4}
    """)
#: The same grid with jobs of ~0.5 s: long enough to stop a sweep on one worker midway.
MEDIUM = SMALL.replace("duration: 20.0", "duration: 150.0").replace(
    "name: slurmtest", "name: slurmmedium"
)
#: Jobs of ~4 s: a sweep that outlasts SLURM's time-limit check (every 30 s) with one worker
#: left after the cancellation (at 2 s per job, a quiet machine finished it first once).
SLOW = SMALL.replace("duration: 20.0", "duration: 1200.0").replace(
    "name: slurmtest", "name: slurmslow"
)


def _start_slurm(where: str) -> str:
    done = subprocess.run(
        ["bash", str(SCRIPT), "start", where], capture_output=True, text=True, timeout=900
    )
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip()[-3000:] or f"slurm.sh exited {done.returncode}")
    return os.path.join(where, "slurm.conf")


@pytest.fixture(scope="session")
def slurm():
    """A single-node SLURM for the session: ``SLURM_CONF`` set, stopped at the end."""
    installed = all(shutil.which(c) for c in ("sbatch", "slurmctld", "slurmd", "munged"))
    if not CI and (not installed or os.geteuid() != 0):
        pytest.skip(HOWTO + ("" if installed else " (slurm-wlm is not installed)"))
    where = tempfile.mkdtemp(prefix="gn-slurm-")  # short: munge's socket path is limited
    before = os.environ.get("SLURM_CONF")
    start = time.perf_counter()
    try:
        conf = _start_slurm(where)
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as exc:
        subprocess.run(["bash", str(SCRIPT), "stop", where], capture_output=True)
        shutil.rmtree(where, ignore_errors=True)
        pytest.fail(f"SLURM did not come up: {exc}", pytrace=False)
    print(f"\nslurm: up in {time.perf_counter() - start:.1f} s under {where}", file=sys.stderr)
    os.environ["SLURM_CONF"] = conf
    try:
        yield conf
    finally:
        subprocess.run(["scancel", "--full", "--user", "root"], capture_output=True)
        subprocess.run(["bash", str(SCRIPT), "stop", where], capture_output=True, timeout=120)
        if before is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = before
        shutil.rmtree(where, ignore_errors=True)


def _prologue() -> list[str]:
    """What a job script needs to find this gridnoise: the venv and PYTHONPATH."""
    lines = []
    if os.environ.get("VIRTUAL_ENV"):
        lines.append(f"source {os.environ['VIRTUAL_ENV']}/bin/activate")
    if os.environ.get("PYTHONPATH"):
        lines.append(f"export PYTHONPATH={os.environ['PYTHONPATH']}")
    return lines


def _with_cluster(text: str, tmp_path: Path, **section) -> str:
    spec = {
        "kind": "slurm",
        "cores": 1,
        "memory": "2GB",
        "walltime": "00:10:00",
        "log_directory": str(tmp_path / "slurm-logs"),
        "job_script_prologue": _prologue(),
        "scheduler_options": {"dashboard_address": ":0"},
        **section,
    }
    return text + yaml.safe_dump({"cluster": spec}, default_flow_style=None, width=1000)


def _gridnoise(*args: str, cwd: Path, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "gridnoise", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def _run(text: str, store: Path, *extra: str, timeout: float = 300) -> str:
    cfg = store.with_suffix(".yaml")
    cfg.write_text(text)
    proc = _gridnoise("run", str(cfg), "-o", str(store), "--no-progress", *extra, cwd=store.parent)
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err[-3000:]
    return out


class _References:
    """The sweeps ``small``, ``medium`` and ``slow`` on a LocalCluster of two workers,
    each run the first time a test asks for it (the default suite needs only ``small``)."""

    TEXTS = {"small": SMALL, "medium": MEDIUM, "slow": SLOW}

    def __init__(self, where: Path):
        self.where = where
        self.finished: set[str] = set()  # a run that failed leaves no reference behind

    def __getitem__(self, name: str) -> Path:
        store = self.where / f"{name}.zarr"
        if name not in self.finished:
            _run(self.TEXTS[name], store, "--workers", "2", "--overwrite")
            self.finished.add(name)
        return store


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    return _References(tmp_path_factory.mktemp("reference"))


def _jobs() -> dict[str, str]:
    """``{job id: state}`` of the batch jobs queued or running."""
    out = subprocess.run(
        ["squeue", "-h", "-o", "%i %T"], capture_output=True, text=True, check=True
    ).stdout
    return dict(line.split() for line in out.splitlines() if line.strip())


def _state(job_id: str) -> str:
    out = subprocess.run(["scontrol", "show", "job", job_id], capture_output=True, text=True).stdout
    return next((w.split("=")[1] for w in out.split() if w.startswith("JobState=")), "?")


def _done(store: Path) -> int:
    try:
        return int(np.count_nonzero(zarr.open_group(str(store), mode="r")["done"][...]))
    except Exception:  # not created yet, or a chunk being replaced
        return 0


def _wait(condition, timeout: float, what: str, proc: subprocess.Popen | None = None) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the sweep ended before {what}: {proc.stderr.read()[-2000:]}")
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.25)


def test_two_batch_jobs_finish_the_sweep_bitwise_equal_to_local(slurm, reference, tmp_path):
    store = tmp_path / "slurm.zarr"
    out = _run(_with_cluster(SMALL, tmp_path, jobs=2), store)
    assert "32/32 jobs done, 0 failed (32 computed, 0 already done)" in out
    assert_stores_equal(store, reference["small"], check_attrs=False)
    (run,) = read_runs(store)
    assert run["placement"]["kind"] == "slurm" and len(run["placement"]["job_ids"]) == 2
    assert len(run["workers"]) == 2  # both batch jobs ran jobs
    assert list(tmp_path.glob("slurm-logs/*.err")), "the batch jobs wrote no logs"


@pytest.mark.slow  # 3-4 min: SLURM checks time limits every 30 s, then replaces the jobs
def test_cancelled_job_and_walltime_are_replaced_nothing_lost_or_duplicated(
    slurm, reference, tmp_path
):
    reference["slow"]  # run now, before the clock of the waits below starts
    store, cfg = tmp_path / "slow.zarr", tmp_path / "slow.yaml"
    cfg.write_text(_with_cluster(SLOW, tmp_path, jobs=2))
    proc = _gridnoise("run", str(cfg), "-o", str(store), "--no-progress", cwd=tmp_path)
    try:
        _wait(lambda: _done(store) >= 1, 180, "the first results", proc)
        first, second = sorted(_jobs(), key=int)[:2]
        subprocess.run(["scancel", first], check=True)  # a lost node
        _wait(lambda: _state(first) == "CANCELLED", 30, "the cancellation", proc)
        # the batch system's walltime: a limit the job has already run past (for a while,
        # until adapt's replacements come up, no worker is left)
        subprocess.run(["scontrol", "update", f"JobId={second}", "TimeLimit=0"], check=True)
        _wait(lambda: _state(second) == "TIMEOUT", 60, "the walltime kill", proc)
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            proc.wait(60)
        proc.stdout.close()  # also when a wait above failed: no pipe left for the next test
        proc.stderr.close()
    assert proc.returncode == 0, err[-3000:]
    assert "32/32 jobs done, 0 failed (32 computed, 0 already done)" in out
    assert_stores_equal(store, reference["slow"], check_attrs=False)
    (run,) = read_runs(store)
    assert {first, second} < set(run["placement"]["job_ids"])  # and their replacements
    assert run["computed"] == 32 and sum(run["workers"].values()) == 32  # each job once


def _interrupt_midway(text: str, store: Path, *extra: str) -> None:
    """Start a sweep, stop it with SIGTERM (a batch system's notice) once it has results."""
    cfg = store.with_suffix(".yaml")
    cfg.write_text(text)
    proc = _gridnoise("run", str(cfg), "-o", str(store), "--no-progress", *extra, cwd=store.parent)
    try:
        _wait(lambda: _done(store) >= 1, 180, "the first results", proc)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=120)
    assert 1 <= _done(store) < 32


@pytest.mark.slow  # 3 min; the default suite resumes across placements without SLURM
def test_store_begun_locally_resumes_on_slurm_and_back(slurm, reference, tmp_path):
    reference["medium"]  # run now, before the sweeps it is compared with
    on_slurm = _with_cluster(MEDIUM, tmp_path, jobs=2)
    local_first = tmp_path / "local-first.zarr"
    _interrupt_midway(MEDIUM, local_first, "--workers", "1")
    out = _run(on_slurm, local_first)
    assert "32/32 jobs done, 0 failed" in out and " 0 already done" not in out
    assert_stores_equal(local_first, reference["medium"], check_attrs=False)
    assert [r["placement"]["kind"] for r in read_runs(local_first)] == ["local", "slurm"]

    slurm_first = tmp_path / "slurm-first.zarr"
    _interrupt_midway(_with_cluster(MEDIUM, tmp_path, jobs=1), slurm_first)
    _wait(lambda: not _jobs(), 60, "the interrupted sweep's batch jobs to end")
    out = _run(MEDIUM, slurm_first, "--workers", "2")
    assert "32/32 jobs done, 0 failed" in out and " 0 already done" not in out
    assert_stores_equal(slurm_first, reference["medium"], check_attrs=False)
    assert [r["placement"]["kind"] for r in read_runs(slurm_first)] == ["slurm", "local"]


def test_adapt_grows_batch_jobs_with_the_queue_and_shrinks_them_when_empty(
    slurm, reference, tmp_path
):
    from distributed import Client

    from gridnoise.job import store_attrs, store_depends_on
    from gridnoise.jobs import prepare_sweep
    from sweep import make_jobqueue_cluster, run_sweep

    cfg_path = tmp_path / "adapt.yaml"
    cfg_path.write_text(
        _with_cluster(SMALL, tmp_path, adapt={"minimum_jobs": 0, "maximum_jobs": 2})
    )
    cfg, _text, ctx, space, template, job_fn = prepare_sweep(cfg_path)
    counts = []
    with make_jobqueue_cluster(cfg.cluster) as cluster, Client(cluster) as client:
        assert not _jobs()  # nothing queued: no batch job
        for store in (tmp_path / "a.zarr", tmp_path / "b.zarr"):
            result = run_sweep(
                space,
                job_fn,
                store,
                template,
                client=client,
                attrs=store_attrs(cfg, ctx),  # as `gridnoise run` gives them
                depends_on=store_depends_on(cfg, template),
                progress=lambda *_: counts.append(len(_jobs())),
            )
            assert result.ok and result.computed == 32
            assert max(counts) == 2  # grew to maximum_jobs with 32 jobs queued
            counts.clear()
            _wait(lambda: not _jobs(), 90, "adapt to cancel the idle batch jobs")
    for store in (tmp_path / "a.zarr", tmp_path / "b.zarr"):
        assert_stores_equal(store, reference["small"], check_attrs=False)
