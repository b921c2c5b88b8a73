"""The command line: user mistakes give one line and exit code 2, and nothing is written."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import xarray as xr

from gridnoise.cli import main
from gridnoise.config import ConfigError, parse_config

DATA = Path(__file__).parent / "data"
QUICKSTART = Path(__file__).parents[1] / "configs" / "quickstart.yaml"

GOOD = textwrap.dedent("""\
    name: clitest
    seed: 7
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1], placements: 1}
    simulation: {dt: 0.01, duration: 20.0, burn_in: 5.0, realisations: 4}
    """)


def _run(tmp_path, capsys, text, *extra):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    rc = main(
        [
            "run",
            str(cfg),
            "-o",
            str(tmp_path / "out.zarr"),
            "--workers",
            "1",
            "--no-progress",
            *extra,
        ]
    )
    return rc, capsys.readouterr()


BAD = [
    ("unknown top-level key", GOOD + "colour: blue\n", "colour: unknown key"),
    (
        "unknown nested key",
        GOOD.replace("sigma: 0.05", "sigmaa: 0.05"),
        "noise.sigmaa: unknown key",
    ),
    ("wrong type", GOOD.replace("seed: 7", "seed: seven"), "seed: Input should be a valid integer"),
    ("missing key", GOOD.replace("seed: 7\n", ""), "seed: required key missing"),
    (
        "non-positive tau0",
        GOOD.replace("tau0: [0.5]", "tau0: [0.5, -1]"),
        "noise.tau0.1: Input should be greater than 0",
    ),
    ("unknown grid", GOOD.replace("case118", "case999"), "unknown grid 'case999'; available: gb"),
    (
        "case and file",
        GOOD.replace("{case: case118}", "{case: case118, file: x.m}"),
        "grid: give exactly one of",
    ),
    (
        "unreadable grid file",
        GOOD.replace("{case: case118}", "{file: " + str(DATA / "broken.m") + "}"),
        "broken.m' is not a readable MATPOWER case",
    ),
    (
        "too many sources",
        GOOD.replace("n_sources: [1]", "n_sources: [1, 500]"),
        "sources.n_sources: 500 exceeds the 118 candidate buses",
    ),
    (
        "dt beyond RK4 bound",
        GOOD.replace(
            "dt: 0.01, duration: 20.0, burn_in: 5.0",
            "dt: 2.0, scheme: rk4, duration: 20.0, burn_in: 4.0",
        ),
        "simulation.dt: 2 s exceeds the largest stable rk4 step",
    ),
    (
        "Levy bound",
        GOOD.replace("skewness: -0.5, kurtosis: 2.0", "skewness: 2.0, kurtosis: 1.0"),
        "skewness**2 <= (8/9)*kurtosis",
    ),
    (
        "unknown profile",
        GOOD.replace("profile: homogeneous, m: 1.0, d: 0.5", "profile: heavy"),
        "inertia.0.profile: Input should be 'homogeneous'",
    ),
    (
        "profile parameter",
        GOOD.replace("m: 1.0, d: 0.5", "m: 1.0, d: 0.5, H: 4"),
        "profile 'homogeneous' takes ['d', 'm'], not ['H']",
    ),
    ("burn-in too long", GOOD.replace("burn_in: 5.0", "burn_in: 50.0"), "burn_in must be shorter"),
    (
        "unknown dynamics",
        GOOD.replace("dt: 0.01", "dt: 0.01, dynamics: quantum"),
        "simulation.dynamics: Input should be 'nonlinear' or 'linear'",
    ),
    (
        "bus not in grid",
        GOOD.replace("{n_sources: [1], placements: 1}", "{nodes: [[999]]}"),
        "sources.nodes: bus 999 is not in grid",
    ),
    (
        "observation bus",
        GOOD.replace("realisations: 4", "realisations: 4, observe: [0]"),
        "simulation.observe: bus 0 is not in grid",
    ),
    ("invalid YAML", GOOD + "  - : [\n", "not valid YAML"),
    (
        "negative realisations",
        GOOD.replace("realisations: 4", "realisations: -4"),
        "simulation.realisations: Input should be greater than or equal to 1",
    ),
]


@pytest.mark.parametrize("text, message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_config_exits_2_with_message_and_writes_nothing(tmp_path, capsys, text, message):
    rc, out = _run(tmp_path, capsys, text)
    assert rc == 2
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gridnoise: error: ")
    assert message in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_config_choices_are_the_integrators_enums_and_stiff_is_ros34pw2():
    # one enum per choice (gridnoise.options): the config holds gridnoise.dynamics' and
    # gridnoise.grids' members; YAML's `stiff` is ROS34PW2 and is written back as `stiff`
    from gridnoise import dynamics, grids
    from gridnoise.overrides import dump_config

    text = QUICKSTART.read_text().replace("scheme: auto", "scheme: stiff")
    cfg = parse_config(text)
    assert cfg.simulation.scheme is dynamics.Scheme.ROS34PW2
    assert cfg.simulation.dynamics is dynamics.Dynamics.NONLINEAR
    assert cfg.grid.kron is grids.KronMode.NEGATIVE
    assert "scheme: stiff" in dump_config(cfg)
    assert parse_config(dump_config(cfg)) == cfg
    with pytest.raises(ConfigError, match="scheme: Input should be 'auto', 'rk4' or 'stiff'"):
        parse_config(text.replace("scheme: stiff", "scheme: ros34pw2"))


def test_reading_a_config_imports_no_numba_kernels_and_no_grid_reader():
    code = (
        "import sys, gridnoise.config; "
        "print(sorted(m for m in ('numba', 'gridnoise.dynamics', 'gridnoise.grids', "
        "'pandapower') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_missing_config_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.yaml")]) == 2
    assert "cannot read config" in capsys.readouterr().err


def test_bad_grid_name_lists_grids_without_traceback():
    p = subprocess.run(
        [sys.executable, "-m", "gridnoise", "grid", "nosuch"], capture_output=True, text=True
    )
    assert p.returncode == 2
    assert (
        "available: gb, pegase1354, pegase2869, pegase9241, case118, case300, iceland" in p.stderr
    )
    assert "Traceback" not in p.stderr


def test_grids_lists_catalogue(capsys):
    assert main(["grids"]) == 0
    out = capsys.readouterr().out
    assert "pegase9241" in out and "CC-BY-4.0" in out and "9241" in out


def test_grid_summary_reports_spectrum_and_rk4_step(capsys):
    assert main(["grid", "case300"]) == 0
    out = capsys.readouterr().out
    assert "300 raw -> 299 prepared" in out
    assert "negative eigenvalues of the susceptance Laplacian: raw 1, prepared 0" in out
    assert "largest stable dt" in out and "lambda_N/lambda_2" in out


def test_grid_prints_the_dispatch_of_a_users_case_file(capsys):
    """The balanced six-bus file is reported balanced, with the slack's 100 MW kept."""
    assert main(["grid", str(DATA / "case6_balanced.m")]) == 0
    out = capsys.readouterr().out
    assert "dispatch    generation 280 MW, demand 280 MW" in out
    assert "mismatch 0 pu (0.0% of load)" in out
    assert "net injection at generator buses (MW): bus 1 100, bus 2 70, bus 3 90" in out


def test_run_show_resume_and_refuse_other_config(tmp_path, capsys):
    """A small real sweep: the store opens in plain xarray, a rerun computes nothing,
    a different config on the same store is refused with exit code 2."""
    rc, out = _run(tmp_path, capsys, GOOD)
    assert rc == 0, out.err
    ds = xr.open_zarr(tmp_path / "out.zarr")
    assert bool(ds.done.all())
    assert ds.node.values.tolist() == list(range(1, 119))
    assert float(ds.variance.isel(node=0).squeeze()) > 0
    assert ds.tau0.attrs["units"] == "s"
    rc, out = _run(tmp_path, capsys, GOOD)
    assert rc == 0 and "0 computed, 1 already done" in out.out
    rc, out = _run(tmp_path, capsys, GOOD.replace("seed: 7", "seed: 8"))
    assert rc == 2 and "gridnoise: error:" in out.err
    assert main(["show", str(tmp_path / "out.zarr")]) == 0
    assert "1 done, 0 failed" in capsys.readouterr().out


def test_output_piped_into_a_reader_that_closes_early_is_no_traceback(tmp_path):
    """``gridnoise example | true``: the reader is gone before the first line is written
    (the interpreter's start-up alone outlasts it); the command ends quietly, exit 0."""
    proc = subprocess.run(
        ["bash", "-c", f"set -o pipefail; {sys.executable} -m gridnoise example | true"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.returncode == 0
