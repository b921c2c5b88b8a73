"""Guard rails: ``gridnoise run`` warns when a config's jobs get too few independent
samples for the statistics they estimate; ``gridnoise grid`` prints the slowest
relaxation time those samples are counted against."""

from __future__ import annotations

import logging
import math
import subprocess
import sys

import pytest
from test_cli import GOOD  # case118, one job of 4 realisations x 15 s at tau0 = 0.5 s

from gridnoise.cli import main
from gridnoise.jobs import SampleBudget, prepare_sweep, sample_budgets

#: GOOD with the paper's short-tau0 noise (a3 = -1.4, a4 = 18.9): 4 x 15 s at tau0 = 0.5 s
#: realise few of its rare large jumps, so its measured kurtosis falls far short of 18.9
HEAVY = GOOD.replace("skewness: -0.5, kurtosis: 2.0", "skewness: -1.4, kurtosis: 18.9")


@pytest.fixture(scope="module")
def heavy(tmp_path_factory):
    """A real store of HEAVY made by the console script (its stderr is what a user sees),
    a resume of it and its report (in-process, through the CLI's main)."""
    import contextlib
    import io

    tmp = tmp_path_factory.mktemp("heavy")
    cfg = tmp / "heavy.yaml"
    cfg.write_text(HEAVY)
    store = tmp / "heavy.zarr"
    argv = ["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"]
    run = subprocess.run([sys.executable, "-m", "gridnoise", *argv], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    out, err = io.StringIO(), io.StringIO()
    logged = logging.StreamHandler(err)  # the resume's log lines, wherever the CLI sends them
    logged.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    logging.getLogger().addHandler(logged)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            assert main(argv) == 0
            assert main(["report", str(store), "-o", str(tmp / "rep")]) == 0
    finally:
        logging.getLogger().removeHandler(logged)
    again = subprocess.CompletedProcess(argv, 0, out.getvalue(), err.getvalue())
    return {"cfg": cfg, "store": store, "run": run, "again": again, "out": tmp / "rep"}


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


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if "independent samples per job" in line]


def test_a_run_with_too_few_samples_warns_once_before_it_and_a_resume_does_not(heavy, slowest):
    (line,) = _warnings(heavy["run"].stderr)  # one inertia, one tau0: one line, on stderr
    assert line.startswith("WARNING gridnoise: inertia 'homogeneous(m=1.0,d=0.5)', tau0 = 0.5 s")
    n_eff = 4 * (20.0 - 5.0) / max(0.5, slowest)
    assert f"about {n_eff:,.0f} independent samples" in line
    assert f"slowest relaxation {slowest:.3g} s" in line
    assert f"skewness {math.sqrt(6 / n_eff):.2g}" in line
    assert f"excess kurtosis {math.sqrt(24 / n_eff):.2g}" in line
    assert "a3 = -1.4, a4 = 18.9" in line
    assert "Traceback" not in heavy["run"].stderr
    # the run itself went on (a warning, not an error)
    assert "1/1 jobs done" in heavy["run"].stdout
    # the store is complete: resuming runs nothing and warns of nothing
    assert _warnings(heavy["again"].stderr) == []
    assert "0 computed, 1 already done" in heavy["again"].stdout


def _section(text: str, heading: str) -> list[list[str]]:
    part = text.split(heading, 1)[1].split("\n## ", 1)[0]
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in part.splitlines()
        if line.startswith("| ") and not line.startswith("| inertia") and "---" not in line
    ]
    return [r for r in rows if r and r[0] not in ("source",)]


def test_report_marks_realised_noise_more_than_3_sigma_from_the_target(heavy):
    import xarray as xr

    text = (heavy["out"] / "summary.md").read_text(encoding="utf-8")
    (row,) = _section(text, "## Realised noise")
    ds = xr.open_zarr(heavy["store"])
    n = 1 * 4 * (20.0 - 5.0) / 0.5  # M R (duration - burn_in) / tau0
    a3 = float(ds.noise_skewness.squeeze())
    a4 = float(ds.noise_kurtosis.squeeze())
    z3, z4 = (a3 + 1.4) / math.sqrt(6 / n), (a4 - 18.9) / math.sqrt(24 / n)
    assert row[2] == "-1.4" and row[5] == "18.9"
    assert float(row[4]) == pytest.approx(abs(z3), abs=0.01)
    assert float(row[7]) == pytest.approx(abs(z4), abs=0.01)
    # 120 near-independent values of a3 = -1.4 noise: the realised skewness misses by
    # far more than 3 standard errors (z3 = 11 with this seed)
    assert max(abs(z3), abs(z4)) > 3
    assert row[8] == f"{int(abs(z3) > 3) + int(abs(z4) > 3)}/1" and row[9] == "!"
    assert "! some jobs' realised a3 or a4 is more than 3σ from the target" in text


def test_report_marks_agreement_below_0_9_and_unconstrained_fits(heavy):
    text = (heavy["out"] / "summary.md").read_text(encoding="utf-8")
    agreement = _section(text, "## Agreement of simulation with theory")
    assert len(agreement) == 3  # variance, skewness, kurtosis
    for row in agreement:
        assert row[7] == ("!" if float(row[3]) < 0.9 else ""), row
    decay = [
        [c.strip() for c in line.strip("|").split("|")]
        for line in text.split("## Distance decay", 1)[1].splitlines()
        if line.startswith("| simulation |") or line.startswith("| theory |")
    ]
    assert decay
    for row in decay:
        unbounded = "∞" in row[5] + row[6] or "—" in row[5] + row[6]
        assert row[9] == ("! not constrained" if unbounded else ""), row


def test_report_figures_carry_the_configs_fingerprint_and_version(heavy):
    from gridnoise import __version__
    from gridnoise.jobs import fingerprint
    from gridnoise.provenance import read_figure_metadata

    pngs = sorted(heavy["out"].glob("*.png"))
    assert pngs
    expected = {
        "gridnoise-config-fingerprint": fingerprint(HEAVY),
        "gridnoise-version": __version__,
        "gridnoise-config": "clitest",
    }
    for png in pngs:
        assert read_figure_metadata(png) == expected, png.name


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
