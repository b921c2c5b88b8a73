"""Batch-system clusters from a `cluster:` config section (dask-jobqueue).

What is checked: the sample `configs/cluster-slurm.yaml` builds a SLURM job
script with its directives and single-threaded workers (no job is submitted),
and malformed sections are refused naming the key and the allowed values.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

import sweep
from sweep import JOBQUEUE_KINDS, make_jobqueue_cluster, run_sweep
from sweep.testing import example_job, example_space, example_template

pytest.importorskip("dask_jobqueue")

SAMPLE = Path(sweep.__file__).resolve().parents[1] / "configs" / "cluster-slurm.yaml"


def test_sample_slurm_section_builds_a_job_script(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the cluster creates its log directory here
    spec = yaml.safe_load(SAMPLE.read_text())["cluster"]
    assert spec["kind"] == "slurm"
    spec["jobs"] = 0  # build, do not submit
    # a free port: another test file's scheduler may hold dask's default 8787 (dask then
    # warns, and the suite's warnings are errors)
    spec["scheduler_options"] = {"dashboard_address": ":0"}
    cluster = make_jobqueue_cluster(spec)
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    for line in (
        "#SBATCH -p normal",
        "#SBATCH -A my-project",
        "#SBATCH --cpus-per-task=32",
        "#SBATCH -t 04:00:00",
        "#SBATCH --constraint=cpu",
        "source ~/venvs/gridnoise/bin/activate",
    ):
        assert line in script
    assert "--nthreads 1" in script and "--nworkers 32" in script


@pytest.mark.parametrize(
    "spec, message",
    [
        ({"kind": "kubernetes"}, "cluster.kind must be one of"),
        (
            {"kind": "slurm", "cores": 2, "memory": "1GB", "colour": "red"},
            "unknown keys \\['colour'\\]",
        ),
        (
            {"kind": "pbs", "cores": 2, "memory": "1GB", "jobs": -1},
            "cluster.jobs must be a non-negative",
        ),
        (
            {"kind": "slurm", "cores": 2, "memory": "1GB", "jobs": 1, "adapt": {"maximum_jobs": 2}},
            "not both",
        ),
        (
            {"kind": "slurm", "cores": 2, "memory": "1GB", "adapt": {"max": 2}},
            "cluster.adapt must be",
        ),
    ],
)
def test_malformed_cluster_sections_are_refused(spec, message):
    with pytest.raises(ValueError, match=message):
        make_jobqueue_cluster(spec)


def test_known_kinds_are_dask_jobqueue_classes():
    import dask_jobqueue

    assert all(hasattr(dask_jobqueue, name) for name in JOBQUEUE_KINDS.values())


@pytest.mark.parametrize(
    "where, message",
    [
        ({"workers": 2, "scheduler": "tcp://127.0.0.1:1"}, "at most one of workers, scheduler"),
        ({"workers": 0}, "workers must be a positive integer"),
        ({"cluster": {"kind": "slurm", "colour": "red"}}, "unknown keys"),
    ],
)
def test_where_to_run_is_checked_before_the_store_is_created(tmp_path, where, message):
    with pytest.raises(ValueError, match=message):
        run_sweep(example_space(), example_job, tmp_path / "s.zarr", example_template(), **where)
    assert not (tmp_path / "s.zarr").exists()
