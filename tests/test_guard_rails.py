"""Guard rails: ``gridnoise run`` warns when a config's jobs get too few independent
samples for the statistics they estimate; ``gridnoise grid`` prints the slowest
relaxation time those samples are counted against."""

from __future__ import annotations

import math

import pytest
from test_cli import GOOD  # case118, one job of 4 realisations x 15 s at tau0 = 0.5 s

from gridnoise.cli import main
from gridnoise.jobs import SampleBudget, prepare_sweep, sample_budgets


def _warnings(caplog) -> list[str]:
    """The sample-size warnings logged (the CLI's handler writes them to stderr as
    ``WARNING gridnoise: ...``; under pytest the log capture holds them)."""
    return [
        f"{r.levelname} {r.name}: {r.getMessage()}"
        for r in caplog.records
        if "independent samples per job" in r.getMessage()
    ]


@pytest.fixture(scope="module")
def slowest(shipped_grid, operating_point) -> float:
    """The slowest relaxation time (s) of case118 with m = 1, d = 0.5, computed directly."""
    import numpy as np

    from gridnoise.dynamics import SwingSystem, slowest_relaxation

    grid = shipped_grid("case118")
    n = grid.n_buses
    system = SwingSystem.from_grid(
        grid, operating_point("case118").theta, np.ones(n), np.full(n, 0.5)
    )
    return slowest_relaxation(system)


def test_a_run_with_too_few_samples_warns_once_before_it_and_a_resume_does_not(
    tmp_path, capsys, caplog, slowest
):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    store = tmp_path / "out.zarr"
    argv = ["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    out = capsys.readouterr()
    (line,) = _warnings(caplog)  # one inertia, one tau0: one line
    assert line.startswith("WARNING gridnoise: inertia 'homogeneous(m=1.0,d=0.5)', tau0 = 0.5 s")
    n_eff = 4 * (20.0 - 5.0) / max(0.5, slowest)
    assert f"about {n_eff:,.0f} independent samples" in line
    assert f"slowest relaxation {slowest:.3g} s" in line
    assert f"skewness {math.sqrt(6 / n_eff):.2g}" in line
    assert f"excess kurtosis {math.sqrt(24 / n_eff):.2g}" in line
    assert "a3 = -0.5, a4 = 2" in line
    assert "Traceback" not in out.err
    # the store is complete: resuming runs nothing and warns of nothing
    caplog.clear()
    assert main(argv) == 0
    assert _warnings(caplog) == []


def test_a_theory_only_config_has_no_sample_budget(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        GOOD.replace(
            "simulation: {dt: 0.01, duration: 20.0, burn_in: 5.0, realisations: 4}",
            "simulation: false",
        )
    )
    prepared = prepare_sweep(cfg)
    assert sample_budgets(prepared.cfg, prepared.ctx) == []


def test_the_budget_counts_samples_over_the_longer_of_tau0_and_the_slowest_relaxation():
    fast = SampleBudget("h", 0.5, 4.0, 16, 1000.0, -0.5, 2.0)
    assert fast.n_eff == pytest.approx(16 * 1000 / 4.0)  # the grid decorrelates slower
    slow = SampleBudget("h", 40.0, 4.0, 16, 1000.0, -0.5, 2.0)
    assert slow.n_eff == pytest.approx(16 * 1000 / 40.0)  # the noise does
    # 4000 samples: se(skewness) = 0.039 <= 0.125, se(kurtosis) = 0.077 <= 0.5
    assert fast.enough
    # 400 samples: se(skewness) = 0.12 <= 0.125 and se(kurtosis) = 0.24 <= 0.5
    assert slow.enough
    # a3 = -0.15 (Fig. 3's long tau0) needs se <= 0.0375, n_eff >= 4267
    assert not SampleBudget("h", 40.0, 4.0, 16, 1000.0, -0.15, 0.4).enough
    assert SampleBudget("h", 40.0, 4.0, 16, 11000.0, -0.15, 0.4).enough
    # Gaussian noise (a3 = a4 = 0): only the floor of 100 samples applies
    assert not SampleBudget("h", 40.0, 4.0, 1, 3000.0, 0.0, 0.0).enough
    assert SampleBudget("h", 40.0, 4.0, 2, 3000.0, 0.0, 0.0).enough


def test_grid_prints_the_slowest_relaxation_time(capsys, slowest):
    assert main(["grid", "case118"]) == 0
    out = capsys.readouterr().out
    assert f"relaxation  slowest relaxation time {slowest:.3g} s" in out
