"""A sweep whose local workers are gone for good stops with one clear error.

What is checked: a LocalCluster scaled to zero workers mid-sweep (nothing will bring
them back) makes :func:`sweep.run_sweep` raise :class:`sweep.SweepError` after the
grace period instead of waiting forever, the store keeps every finished job, the run
record says ``interrupted``, and a rerun finishes the rest; local workers that cannot
start at all (a worker process that dies while importing) give one line from the CLI's
engine, not a ``RuntimeError`` from distributed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import zarr
from distributed import Client, LocalCluster

import sweep
import sweep._driver as driver
from sweep import SweepError, read_runs
from sweep.testing import (
    example_job,
    example_space,
    run_example,
)

REPO = Path(sweep.__file__).resolve().parents[1]
N_JOBS = example_space().size


def _run(store, job_fn=example_job, **kwargs):
    return run_example(store, job_fn, attrs={"config": "name: example\n"}, **kwargs)


def _done(store: Path) -> int:
    return int(zarr.open_group(store, mode="r")["done"][...].sum())


def test_a_local_cluster_that_lost_its_workers_stops_the_sweep(tmp_path, monkeypatch):
    import functools

    monkeypatch.setattr(driver, "LOCAL_WORKER_GRACE", 3.0)
    store = tmp_path / "lost.zarr"
    slow = functools.partial(example_job, sleep=0.3)
    with (
        LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        done = threading.Event()

        def scale_down_after_some_jobs():
            while not done.is_set():
                if store.exists() and (store / "done").exists() and _done(store) >= 1:
                    break
                time.sleep(0.2)
            cluster.scale(0)

        threading.Thread(target=scale_down_after_some_jobs, daemon=True).start()
        raised: list[BaseException] = []

        def sweep_in_thread():  # a thread, so that a sweep that never returns fails the test
            try:
                _run(store, slow, client=client, flush_interval=0.2, max_in_flight=2)
            except BaseException as exc:
                raised.append(exc)

        start = time.monotonic()
        runner = threading.Thread(target=sweep_in_thread, daemon=True)
        runner.start()
        runner.join(timeout=600)  # a guard against a hang, not a speed limit
        done.set()
        waited = time.monotonic() - start
        assert not runner.is_alive(), f"the sweep still waits for workers after {waited:.0f} s"
    assert len(raised) == 1 and isinstance(raised[0], SweepError), raised
    assert "no worker for" in str(raised[0])
    kept = _done(store)
    assert 1 <= kept < N_JOBS
    assert read_runs(store)[-1]["status"] == "interrupted"
    result = _run(store, workers=1)
    assert result.ok and result.computed == N_JOBS - kept


def test_local_workers_that_cannot_start_give_one_line(tmp_path):
    """A worker process that dies on start (here: its main module imports a broken one)."""
    (tmp_path / "broken_dependency.py").write_text("raise ImportError('broken on purpose')\n")
    script = tmp_path / "start.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import sys
            from gridnoise.cli import main
            if __name__ == "__main__":
                sys.path.insert(0, {str(tmp_path)!r})
                sys.exit(main(["run", {str(REPO / "configs" / "quickstart.yaml")!r},
                               "-o", {str(tmp_path / "q.zarr")!r}, "--workers", "1",
                               "--no-progress"]))
            else:  # a spawned worker re-imports the main module as __mp_main__
                import broken_dependency  # noqa: F401
            """
        )
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])),
    }
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 1, proc.stderr[-2000:]
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("gridnoise: error: could not start 1 local dask worker"), last
    # the dying worker's own traceback is the log that says why; the CLI adds none
    assert "broken on purpose" in proc.stderr
    assert "Nanny failed to start." not in proc.stderr and "_cluster.py" not in proc.stderr
