"""Dask's housekeeping on the processes a sweep starts.

What is checked: workers started by :func:`sweep.connect` tick their event loop once a
second and run dask's statistical profiler only when asked (a sweep with per-job limits
runs its jobs in child processes the profiler cannot see); batch jobs get the same
settings as ``DASK_*`` variables ahead of the spec's own prologue, under names that
dask reads back as those settings; a worker that closes does not log the heartbeat error
that distributed logs, with a traceback, when a heartbeat is in flight as it closes.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from types import SimpleNamespace

import dask
import pytest
from distributed.core import Status

from sweep import make_jobqueue_cluster
from sweep._cluster import _ClosingHeartbeat, connect

PROFILE = "distributed.worker.profile.enabled"
TICK = "distributed.admin.tick.interval"


def _settings() -> tuple[bool, str]:
    return dask.config.get(PROFILE), dask.config.get(TICK)


@pytest.mark.parametrize("profile", [True, False])
def test_local_workers_get_the_tick_and_the_profiler_as_asked(profile):
    with connect(workers=1, profile=profile) as client:
        (seen,) = client.run(_settings).values()
    assert tuple(seen) == (profile, "1s")
    assert dask.config.get(PROFILE) is True  # the caller's own config is left as it was


def test_batch_jobs_export_the_settings_under_names_dask_reads(tmp_path, monkeypatch):
    pytest.importorskip("dask_jobqueue")
    monkeypatch.chdir(tmp_path)  # the cluster creates its log directory here
    spec = {
        "kind": "slurm",
        "cores": 1,
        "memory": "1GB",
        "jobs": 0,
        "job_script_prologue": ["source ~/venv/bin/activate"],
        # a free port: another test file's scheduler may hold dask's default 8787
        "scheduler_options": {"dashboard_address": ":0"},
    }
    cluster = make_jobqueue_cluster(spec, {PROFILE: False, TICK: "1s"})
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    exports = [line for line in script.splitlines() if line.startswith("export DASK_")]
    assert exports == [
        "export DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False",
        "export DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL=1s",
    ]
    assert script.index(exports[-1]) < script.index("source ~/venv/bin/activate")
    env = dict(os.environ)
    env.update(line.removeprefix("export ").split("=", 1) for line in exports)
    code = f"import dask; print(dask.config.get({PROFILE!r}), dask.config.get({TICK!r}))"
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["False", "1s"]


def _heartbeat_filter_installed() -> bool:
    return any(
        isinstance(f, _ClosingHeartbeat) for f in logging.getLogger("distributed.worker").filters
    )


def test_local_workers_drop_the_heartbeat_error_only_while_closing():
    with connect(workers=2) as client:
        assert list(client.run(_heartbeat_filter_installed).values()) == [True, True]
    worker = SimpleNamespace(status=Status.running)
    keep = _ClosingHeartbeat(worker)
    log = logging.getLogger("distributed.worker")
    heartbeat = log.makeRecord(
        log.name, logging.ERROR, __file__, 1, _ClosingHeartbeat.MESSAGE + ".", (), None
    )
    other = log.makeRecord(log.name, logging.ERROR, __file__, 1, "Compute Failed", (), None)
    assert keep.filter(heartbeat) and keep.filter(other)  # running: the scheduler is gone
    for status in (Status.closing, Status.closing_gracefully, Status.closed):
        worker.status = status
        assert not keep.filter(heartbeat) and keep.filter(other)
