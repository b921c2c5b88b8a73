"""Ctrl-C during ``gridnoise run``: the first SIGINT stops the run, every time.

Each case starts the console script in a session of its own, as a shell starts a command,
and sends SIGINT at a moment drawn from a seeded generator: while the client starts its
workers, or while jobs run; once, or twice 0.3 s apart; to the client alone, or to its
whole process group, as a terminal's Ctrl-C does (the worker processes and the job
processes then get it too). The run must stop with exit code 130 and one line
``gridnoise: interrupted ...`` saying how to resume, print no traceback (of the client,
dask, the workers or the jobs), leave no process behind and no lock; run again, it
completes the store, which then equals an uninterrupted run's bit for bit.

The runs join one real dask scheduler with two worker processes started for the module
(``--scheduler``), or start their own local cluster (``--workers 2``).
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from sweep.testing import assert_stores_equal

REPO = Path(__file__).resolve().parents[1]
CASE5 = REPO / "tests" / "data" / "case5_traps.m"
#: 12 jobs of Gaussian noise on the five-bus case, with enough samples for no warning.
CONFIG = f"""\
name: interrupted
seed: 3
grid: {{file: {CASE5}}}
inertia: [{{profile: homogeneous, m: 0.5, d: 2.0}}, {{profile: homogeneous, m: 1.0, d: 4.0}}]
noise: {{model: levy, sigma: 0.02, skewness: 0.0, kurtosis: 0.0, tau0: [0.2, 0.4]}}
sources: {{n_sources: [1, 2, 3]}}
simulation: {{dt: 0.005, duration: 31.0, burn_in: 1.0, realisations: 2}}
"""
ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])),
}
RUN_SECONDS = 600  # a run longer than this is a hang


@dataclass(frozen=True)
class Case:
    """One interrupted run: when, to whom, how often, on which workers."""

    moment: str  # "start": while the client starts (its workers); "jobs": while jobs run
    target: str  # "client" or "group" (a terminal's Ctrl-C)
    twice: bool  # a second SIGINT 0.3 s after the first
    placement: str  # "local" (--workers 2) or "scheduler" (the module's)

    def __str__(self) -> str:
        return f"{self.moment}-{self.target}-{'twice' if self.twice else 'once'}-{self.placement}"


@pytest.fixture(scope="module")
def scheduler():
    """A real dask scheduler with two single-threaded worker processes (kept warm)."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster),
    ):
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def config(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("interrupt") / "interrupted.yaml"
    path.write_text(CONFIG)
    return path


@pytest.fixture(scope="module")
def reference(config, scheduler, tmp_path_factory) -> Path:
    """The store of an uninterrupted run."""
    store = tmp_path_factory.mktemp("reference") / "reference.zarr"
    done = subprocess.run(
        _argv(config, store, "--scheduler", scheduler),
        env=ENV,
        capture_output=True,
        text=True,
        timeout=RUN_SECONDS,
    )
    assert done.returncode == 0, done.stderr
    return store


def _argv(config: Path, store: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "gridnoise", "run", str(config), "-o", str(store), *extra]


def _placement(case: Case, scheduler: str) -> tuple[str, ...]:
    return ("--workers", "2") if case.placement == "local" else ("--scheduler", scheduler)


def _running(store: Path) -> bool:
    """The run record says the workers are connected and jobs go out."""
    try:
        runs = json.loads((store / "_sweep" / "zarr.json").read_text())["attributes"]["runs"]
    except (OSError, ValueError, KeyError, TypeError):  # not there yet, or being written
        return False
    return bool(runs) and runs[-1].get("status") == "running"


def _wait(until, proc: subprocess.Popen, what: str) -> None:
    deadline = time.monotonic() + RUN_SECONDS
    while not until():
        assert proc.poll() is None, f"the run ended before {what}: {proc.communicate()}"
        assert time.monotonic() < deadline, f"no {what} within {RUN_SECONDS} s"
        time.sleep(0.02)


def _left_in_session(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _interrupt(case: Case, rng: random.Random, config: Path, store: Path, scheduler: str):
    """Run the case: ``(exit code, stderr)``, once its process group is empty."""
    proc = subprocess.Popen(
        _argv(config, store, "--no-progress", *_placement(case, scheduler)),
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        first = proc.stdout.readline()  # "gridnoise: 12 jobs on ...": validated, starting
        assert first.startswith("gridnoise: 12 jobs on"), (first, proc.communicate())
        if case.moment == "jobs":
            _wait(lambda: _running(store), proc, "the jobs started")
            time.sleep(rng.uniform(0.0, 1.5))
        else:
            time.sleep(rng.uniform(0.0, 3.0))
        assert proc.poll() is None, f"the run ended before the signal: {proc.communicate()}"
        send = proc.send_signal if case.target == "client" else lambda s: os.killpg(proc.pid, s)
        send(signal.SIGINT)
        if case.twice:
            time.sleep(0.3)
            if proc.poll() is None:
                send(signal.SIGINT)
        out, err = proc.communicate(timeout=RUN_SECONDS)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    deadline = time.monotonic() + 60
    while _left_in_session(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _left_in_session(proc.pid), f"{case}: processes left behind"
    return proc.returncode, err


def _check(case: Case, rng, config, tmp_path: Path, scheduler: str, reference: Path) -> None:
    store = tmp_path / f"{case}.zarr"
    rc, err = _interrupt(case, rng, config, store, scheduler)
    where = f"\n{case}: exit {rc}, stderr:\n{err}"
    assert rc == 130, where
    assert "Traceback" not in err, where
    lines = err.strip().splitlines()
    assert len(lines) <= 2, where  # the dashboard's address, the interrupt's line
    assert lines[-1].startswith("gridnoise: interrupted"), where
    if store.exists():
        assert "run the same command again to resume" in lines[-1], where
    assert not store.with_name(store.name + ".lock").exists(), where
    again = subprocess.run(
        _argv(config, store, "--no-progress", *_placement(case, scheduler)),
        env=ENV,
        capture_output=True,
        text=True,
        timeout=RUN_SECONDS,
    )
    assert again.returncode == 0, f"{case}: the rerun: {again.stderr}"
    assert_stores_equal(store, reference, check_attrs=False)
    assert _attrs(store) == _attrs(reference)


def _attrs(store: Path) -> dict:
    """The store's attributes but when (and with which versions) it was made."""
    import xarray as xr

    with xr.open_zarr(store) as ds:
        return {k: v for k, v in ds.attrs.items() if k not in _WHEN}


_WHEN = ("created", "sweep_created", "sweep_versions")


DEFAULT = [
    Case("start", "group", twice=True, placement="local"),
    Case("jobs", "client", twice=False, placement="scheduler"),
]


@pytest.mark.parametrize("case", DEFAULT, ids=str)
def test_a_sigint_stops_the_run_with_130_one_line_and_a_resumable_store(
    case, config, scheduler, reference, tmp_path
):
    _check(case, random.Random(str(case)), config, tmp_path, scheduler, reference)


@pytest.mark.slow
def test_sigints_at_random_moments_stop_every_run(config, scheduler, reference, tmp_path):
    """Twelve runs, every combination of moment, target, repetition and placement drawn
    from one seeded generator."""
    rng = random.Random(20261225)
    for k in range(12):
        case = Case(
            rng.choice(["start", "jobs"]),
            rng.choice(["client", "group"]),
            rng.random() < 0.5,
            rng.choice(["local", "scheduler"]),
        )
        run = tmp_path / f"run{k}"
        run.mkdir()
        _check(case, rng, config, run, scheduler, reference)
