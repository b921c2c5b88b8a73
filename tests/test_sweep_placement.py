"""Where jobs run is not part of a sweep: workers never see `cluster:`, stores move.

What is checked: the jobs get the config without its execution keys (so a worker thread
never imports dask_jobqueue); the store's fingerprint ignores `cluster:`, `report:` and
`limits:` but not what shapes results; a store begun with `--workers` resumes with a
`cluster:` section or `--scheduler` and records each run's placement; a different sweep is
refused in one short line naming `--overwrite`.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from distributed import LocalCluster

from gridnoise.cli import main
from gridnoise.job import EXECUTION_KEYS, job_config_text
from gridnoise.jobs import fingerprint as _fingerprint
from sweep import read_runs

GOOD = textwrap.dedent("""\
    name: placement
    seed: 7
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1], placements: 2}
    simulation: {dt: 0.01, duration: 20.0, burn_in: 5.0, realisations: 4}
    """)
CLUSTER = 'cluster: {kind: slurm, jobs: 2, cores: 1, memory: 2GB, walltime: "00:20:00"}\n'
REPORT = "report: {node_panels: true}\n"


def _run(tmp_path, capsys, text, *extra):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    rc = main(["run", str(cfg), "-o", str(tmp_path / "out.zarr"), "--no-progress", *extra])
    return rc, capsys.readouterr()


def test_jobs_get_the_config_without_execution_keys():
    pytest.importorskip("dask_jobqueue")
    job = job_config_text(GOOD + CLUSTER + REPORT)
    assert not any(f"{key}:" in job for key in EXECUTION_KEYS)
    assert "seed: 7" in job and "case118" in job
    assert "map: true" in job_config_text(GOOD + "report: {map: true, node_panels: true}\n")


def test_a_job_on_a_worker_thread_does_not_import_dask_jobqueue(tmp_path):
    """The failure of every job under SLURM: the config parsed on a worker thread."""
    pytest.importorskip("dask_jobqueue")
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD + CLUSTER)
    code = textwrap.dedent(f"""\
        import sys, threading
        import numpy as np
        from gridnoise.jobs import prepare_sweep
        cfg, text, ctx, space, template, job_fn = prepare_sweep({str(cfg)!r})
        from gridnoise.job import context
        context.cache_clear()  # as in a fresh worker process
        for name in [m for m in sys.modules if m.split(".")[0] == "dask_jobqueue"]:
            del sys.modules[name]
        out = []
        job = space.job(0)
        t = threading.Thread(target=lambda: out.append(job_fn(job.params, job.seed)))
        t.start(); t.join()
        assert len(out) == 1 and float(out[0].variance.max()) > 0, out
        assert "dask_jobqueue" not in sys.modules
        print("ok")
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]


def test_fingerprint_ignores_where_jobs_run_and_how_reports_look():
    pytest.importorskip("dask_jobqueue")
    base = _fingerprint(GOOD)
    assert _fingerprint(GOOD + CLUSTER) == base
    assert _fingerprint(GOOD + CLUSTER.replace("00:20:00", "04:00:00")) == base
    assert _fingerprint(GOOD + REPORT) == base
    assert (
        _fingerprint("# a comment\n" + GOOD.replace("realisations: 4", "realisations: 4 ")) == base
    )
    assert _fingerprint(GOOD.replace("seed: 7", "seed: 8")) != base
    assert _fingerprint(GOOD + "report: {map: true}\n") != base  # the map is in the store


def test_store_begun_locally_resumes_under_cluster_section_and_scheduler(tmp_path, capsys):
    pytest.importorskip("dask_jobqueue")
    rc, out = _run(tmp_path, capsys, GOOD, "--workers", "1")
    assert rc == 0, out.err
    # --workers wins over the section, which only says where jobs run: nothing to redo
    rc, out = _run(tmp_path, capsys, GOOD + CLUSTER + REPORT, "--workers", "1")
    assert rc == 0 and "0 computed, 2 already done" in out.out, out.err
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as local:
        rc, out = _run(
            tmp_path, capsys, GOOD + CLUSTER, "--scheduler", local.scheduler_address, "--overwrite"
        )
        assert rc == 0, out.err
        address = local.scheduler_address
    runs = read_runs(tmp_path / "out.zarr")
    assert [r["placement"] for r in runs] == [{"kind": "scheduler", "address": address}]
    rc, out = _run(tmp_path, capsys, GOOD, "--workers", "1")
    assert rc == 0 and "0 computed, 2 already done" in out.out, out.err


def test_runs_record_local_placement(tmp_path, capsys):
    rc, out = _run(tmp_path, capsys, GOOD, "--workers", "2")
    assert rc == 0, out.err
    (run,) = read_runs(tmp_path / "out.zarr")
    assert run["placement"]["kind"] == "local" and run["placement"]["workers"] == 2
    assert run["placement"]["address"].startswith("tcp://")


def test_a_different_sweep_is_refused_in_one_short_line_naming_the_flag(tmp_path, capsys):
    rc, out = _run(tmp_path, capsys, GOOD, "--workers", "1")
    assert rc == 0, out.err
    for text in (
        GOOD.replace("seed: 7", "seed: 8"),
        GOOD.replace("placements: 2", "placements: 3"),
    ):
        rc, out = _run(tmp_path, capsys, text, "--workers", "1")
        (line,) = out.err.strip().splitlines()
        assert rc == 2 and line.startswith("gridnoise: error: ")
        assert "holds a sweep of another config (" in line, line
        assert "--overwrite" in line and "overwrite=True" not in line, line
        assert len(line.replace(str(tmp_path / "out.zarr"), "")) < 200, line


@pytest.mark.parametrize(
    "section, message",
    [
        ("cluster: {kind: kubernetes, cores: 1}", "cluster: cluster.kind must be one of"),
        (
            "cluster: {kind: slurm, cores: 1, colour: red}",
            "cluster: unknown keys ['colour'] for kind 'slurm'",
        ),
        ("cluster: {kind: slurm, cores: 1, jobs: 2, adapt: {maximum_jobs: 2}}", "not both"),
    ],
)
def test_a_cluster_section_that_cannot_work_is_a_config_error(tmp_path, capsys, section, message):
    pytest.importorskip("dask_jobqueue")
    rc, out = _run(tmp_path, capsys, GOOD + section + "\n")
    (line,) = out.err.strip().splitlines()
    assert rc == 2 and line.startswith("gridnoise: error: ") and message in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_a_cluster_section_without_dask_jobqueue_names_the_extra(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD + CLUSTER)
    code = textwrap.dedent(f"""\
        import sys
        class Hide:  # an environment without the `cluster` extra
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] == "dask_jobqueue":
                    raise ModuleNotFoundError(name)
        sys.meta_path.insert(0, Hide())
        from gridnoise.cli import main
        sys.exit(main(["run", {str(cfg)!r}, "-o", {str(tmp_path / "o.zarr")!r}]))
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    (line,) = done.stderr.strip().splitlines()
    assert done.returncode == 2 and line.startswith("gridnoise: error: ")
    assert "pip install 'gridnoise[cluster]'" in line, line
    assert not (tmp_path / "o.zarr").exists()


def test_one_job_on_two_workers_runs_on_two_threads_with_the_same_bits(tmp_path, capsys):
    # fewer jobs than --workers: one worker, and the job's simulate() gets the idle
    # core as a second thread (16 realisations: two blocks of 8); its results are
    # bitwise those of the single-threaded run, histograms and observables included
    from sweep.testing import assert_stores_equal

    one = GOOD.replace("placements: 2", "placements: 1").replace(
        "realisations: 4}",
        "realisations: 16, observe: [1, 5]}\nobservables: [angle, frequency, flow]",
    )
    stores = []
    for workers in ("1", "2"):
        store = tmp_path / f"w{workers}.zarr"
        cfg = tmp_path / "one.yaml"
        cfg.write_text(one)
        rc = main(["run", str(cfg), "-o", str(store), "--no-progress", "--workers", workers])
        assert rc == 0, capsys.readouterr().err
        stores.append(store)
    runs = [read_runs(s)[-1]["placement"] for s in stores]
    assert [(r["workers"], r["threads_per_job"]) for r in runs] == [(1, 1), (1, 2)]
    assert_stores_equal(*stores, check_attrs=False)
