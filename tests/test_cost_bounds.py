"""Costs that no run can pay are refused before anything runs: one line, exit 2, no store.

What is checked, through the real CLI (``gridnoise run``): a space too large for one
client to plan (too many jobs, too many random placements), a job whose integration
needs more than ``limits.job_seconds`` even at the optimistic rate
(:data:`gridnoise.jobs.NODE_STEPS_PER_SECOND`), and a job whose memory exceeds what a
worker has, in both job kinds; the engine refuses a space past its planning limits
itself; and every shipped config passes the bounds.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import xarray as xr
from cli_helpers import files_under, one_error_line

from gridnoise.cli import main
from gridnoise.jobs import prepare_sweep, worker_memory
from sweep import (
    MAX_DRAWS,
    MAX_JOBS,
    Axis,
    ParameterSpace,
    RandomAxis,
    SpaceTooLargeError,
    run_sweep,
)

ROOT = Path(__file__).resolve().parents[1]
QUICKSTART = ROOT / "configs" / "quickstart.yaml"
#: The quickstart's grid, inertia and times with a step disturbance instead of noise.
DISTURBANCE = """\
name: costs-disturbance
seed: 3
grid: {case: case118}
inertia:
  - {profile: homogeneous, m: 1.0, d: 0.5}
disturbance: {bus: 69, delta_p: 900.0, at: 0.0, window: 0.5, duration: 2.5, dt: 0.002}
"""
ALL_BUSES = "[" + ", ".join(str(m) for m in range(1, 119)) + "]"
SINGLE = ["inertia=[{profile: homogeneous, m: 1.0, d: 0.5}]", "noise.tau0=[1.0]"]

CASES = [
    (
        "placements 1e8",
        QUICKSTART,
        ["sources.placements=100000000"],
        "sources.placements: the sweep has 1,200,000,000 jobs",
    ),
    (
        "placements 1e12",
        QUICKSTART,
        ["sources.placements=1000000000000"],
        "more than the 2,000,000 one store plans (sweep.MAX_JOBS)",
    ),
    (
        "118 x 10^4 placements (1.18 M jobs)",
        QUICKSTART,
        [*SINGLE, f"sources.n_sources={ALL_BUSES}", "sources.placements=10000"],
        "sources.placements: the sweep draws 1,180,000 random placements (1 inertia x 1 tau0"
        " x 118 n_sources x 10000 placement), more than the 100,000",
    ),
    (
        "118 x 2000 random placements",
        QUICKSTART,
        [*SINGLE, f"sources.n_sources={ALL_BUSES}", "sources.placements=2000"],
        "sources.placements: the sweep draws 236,000 random placements",
    ),
    (
        "duration 1e12 s",
        QUICKSTART,
        ["simulation.duration=1e12"],
        "simulation.duration: one job integrates at least 1.89e+17 node-steps",
    ),
    (
        "dt 1e-9 s",
        QUICKSTART,
        ["simulation.dt=1e-9"],
        "(118 nodes x 16 realisations x 2.5e+11 steps of 1e-09 s)",
    ),
    (
        "100,000 realisations over 250,000 s",
        QUICKSTART,
        ["simulation.realisations=100000", "simulation.duration=250000"],
        "past limits.job_seconds = 172800 s",
    ),
    (
        "100,000 realisations in 1 GiB",
        QUICKSTART,
        ["simulation.realisations=100000", "limits.job_memory=1 GiB"],
        "simulation.realisations: one job needs at least 1.06 GiB of memory (the integrator's",
    ),
    (
        "a tighter job_seconds",
        QUICKSTART,
        ["limits.job_seconds=0.01"],
        "0.0472 s even at 1e+09 node-steps/s, past limits.job_seconds = 0.01 s",
    ),
    (
        "disturbance duration 1e12 s",
        DISTURBANCE,
        ["disturbance.duration=1e12"],
        "disturbance.duration: one job integrates at least 5.9e+16 node-steps",
    ),
    (
        "disturbance trajectory past the host's memory",
        DISTURBANCE,
        ["disturbance.duration=1e7"],
        "disturbance.duration: one job needs at least 6.46 TiB of memory (the trajectory",
    ),
]


def _config(tmp_path: Path, config) -> Path:
    if isinstance(config, Path):
        return config
    path = tmp_path / "c.yaml"
    path.write_text(config)
    return path


@pytest.mark.parametrize(
    "config, overrides, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_a_cost_no_run_can_pay_is_refused_in_one_line_before_a_store(
    tmp_path, capsys, config, overrides, message
):
    path = _config(tmp_path, config)
    store = tmp_path / "out.zarr"
    before = files_under(tmp_path)
    rc = main(["run", str(path), *overrides, "-o", str(store), "--workers", "1", "--no-progress"])
    line = one_error_line(capsys)
    assert rc == 2
    assert message in line, line
    assert not store.exists()
    assert files_under(tmp_path) == before


def test_config_refuses_the_same_costs_as_run(capsys):
    """``gridnoise config`` validates as ``run`` does: the bounds are part of validation."""
    rc = main(["config", str(QUICKSTART), "sources.placements=100000000"])
    assert rc == 2
    assert "sweep.MAX_JOBS" in one_error_line(capsys)


def test_a_space_past_the_planning_limits_is_refused_at_once(tmp_path, capsys):
    """1.18 M placements are refused from the sizes alone, never drawn or listed."""
    overrides = [*SINGLE, f"sources.n_sources={ALL_BUSES}", "sources.placements=10000"]
    prepare_sweep(QUICKSTART, SINGLE)  # the grid and imports warm: what is left is the check
    t0 = time.process_time()
    with pytest.raises(ValueError, match="sweep.MAX_DRAWS"):
        prepare_sweep(QUICKSTART, overrides)
    refused = time.process_time() - t0
    t0 = time.process_time()
    prepare_sweep(QUICKSTART, SINGLE)
    accepted = time.process_time() - t0
    # the refusal costs what validating a one-job space costs, not the space's draws
    assert refused < 3 * accepted + 0.5


def _template() -> xr.Dataset:
    return xr.Dataset({"value": ((), 0.0)})


def _job(params, seed):
    return {"value": 1.0}


def test_the_engine_refuses_a_space_past_max_jobs_before_a_store(tmp_path):
    space = ParameterSpace(
        [Axis("a", list(range(MAX_JOBS // 1000 + 1))), Axis("b", list(range(1000)))], seed=0
    )
    with pytest.raises(SpaceTooLargeError, match="sweep.MAX_JOBS"):
        run_sweep(space, _job, tmp_path / "s.zarr", _template(), workers=1)
    assert not (tmp_path / "s.zarr").exists()


def test_the_engine_refuses_a_space_past_max_draws_before_a_store(tmp_path):
    draws = RandomAxis("r", MAX_DRAWS // 2 + 1, lambda rng, k, p: k, depends_on="m")
    space = ParameterSpace([Axis("m", [1, 2]), draws], seed=0)
    assert space.draw_count == 2 * (MAX_DRAWS // 2 + 1)
    with pytest.raises(SpaceTooLargeError, match="sweep.MAX_DRAWS"):
        run_sweep(space, _job, tmp_path / "s.zarr", _template(), workers=1)
    assert not (tmp_path / "s.zarr").exists()


def test_a_job_of_a_random_axis_is_built_without_listing_the_axis_labels(monkeypatch):
    """Submitting a job costs O(1) in the draws: its label is its index, not a lookup in a
    tuple of every index built per job."""
    space = ParameterSpace([RandomAxis("r", 10**9, lambda rng, k, p: int(rng.integers(9)))], seed=1)
    key = space.job(7).key
    monkeypatch.setattr(RandomAxis, "labels", property(lambda self: pytest.fail("listed")))
    job = space.job(10**9 - 1)
    assert job.labels == {"r": 10**9 - 1}
    assert space.job(7).key == key


def test_a_worker_memory_comes_from_the_limit_the_host_or_the_cluster():
    from gridnoise.config import parse_config

    base = QUICKSTART.read_text()
    import psutil

    cfg = parse_config(base + "\nlimits: {job_memory: 2 GiB}\n")
    host = psutil.virtual_memory().total
    assert worker_memory(cfg, "local")[0] == min(2 * 2**30, host)
    assert worker_memory(cfg, "scheduler")[0] == 2 * 2**30  # the hosts unknown: the limit
    share = parse_config(base)  # 80 % of the host
    assert worker_memory(share, "local")[0] == pytest.approx(0.8 * host)
    assert worker_memory(share, "scheduler")[0] == pytest.approx(0.8 * 64 * 2**40)
    cluster = parse_config(base + "\ncluster: {kind: slurm, cores: 32, memory: 64GB}\n")
    limit, where = worker_memory(cluster, "config")
    assert limit == pytest.approx(0.8 * 64e9 / 32)
    assert "cluster.memory" in where


SHIPPED = sorted(p for p in (ROOT / "configs").glob("*.yaml") if p.stem != "cluster-slurm")
SLURM = ROOT / "configs" / "cluster-slurm.yaml"


@pytest.mark.slow
@pytest.mark.parametrize("config", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_config_passes_the_cost_bounds(config):
    """On local workers (this host), and in the sample SLURM cluster's workers (64 GB per
    batch job over 32 processes)."""
    import yaml

    from gridnoise.jobs import check_job_cost, kind_for

    prepared = prepare_sweep(config, placement="local")
    cfg, ctx = prepared.cfg, prepared.ctx
    cost = kind_for(cfg).job_cost(cfg, ctx)
    assert 0 <= cost.seconds <= cfg.limits.job_seconds
    section = yaml.safe_load(SLURM.read_text())["cluster"]
    check_job_cost(cfg.model_copy(update={"cluster": section}), cost, "config")
