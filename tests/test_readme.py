"""The README says what the commands do: its tables match their output, its recipes run."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from gridnoise.cli import _parser, main

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def _section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start : end if end > 0 else None]


def _table(text: str) -> list[list[str]]:
    rows = [line for line in text.splitlines() if line.startswith("|")]
    return [[c.strip() for c in re.split(r"(?<!\\)\|", r)[1:-1]] for r in rows[2:]]


def test_grids_table_is_what_gridnoise_grids_prints(capsys):
    assert main(["grids"]) == 0
    table = capsys.readouterr().out.split("\n\n")[0].splitlines()
    printed = {line.split()[0]: line.split()[1:5] for line in table[1:]}
    readme = {row[0].strip("`"): row[1:5] for row in _table(_section("Grids"))}
    assert readme == printed
    assert set(readme) == {
        "gb",
        "pegase1354",
        "pegase2869",
        "pegase9241",
        "case118",
        "case300",
        "iceland",
    }


@pytest.mark.parametrize("name", ["case300", "gb"])
def test_grids_counts_are_what_gridnoise_grid_reports(name, capsys):
    """Prepared buses and generator buses of the catalogue = `gridnoise grid NAME`."""
    from gridnoise.grids import CATALOG

    assert main(["grid", name]) == 0
    out = capsys.readouterr().out
    info = CATALOG[name]
    assert f"{info.buses} raw -> {info.prepared_buses} prepared" in out
    assert f"generators  {info.generators} synchronous" in out


def test_every_catalogue_count_matches_the_prepared_grid(shipped_grid):
    from gridnoise.grids import CATALOG

    for name, info in CATALOG.items():
        g = shipped_grid(name)
        assert (g.n_buses, g.n_generators) == (info.prepared_buses, info.generators), name


def test_command_table_names_every_subcommand():
    commands = {
        re.match(r"`gridnoise (\w+)", row[0]).group(1) for row in _table(_section("Command line"))
    }
    sub = next(a for a in _parser()._actions if a.dest == "command")
    assert commands == set(sub.choices)


def test_readme_cites_the_paper_not_a_folder():
    assert "arXiv:2203.00590" in README and "shared/reference" not in README
    assert "pip install -e '.[notebooks]'" in README


@pytest.fixture(scope="module")
def quickstart_store(tmp_path_factory):
    """A short quickstart (same axes' labels, fewer and shorter jobs) as quickstart.zarr."""
    tmp = tmp_path_factory.mktemp("readme")
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "gridnoise",
            "run",
            str(REPO / "configs/quickstart.yaml"),
            "-o",
            "quickstart.zarr",
            "--workers",
            "1",
            "--no-progress",
            "-q",
            "sources.n_sources=[1]",
            "sources.placements=1",
            "simulation.duration=30",
            "simulation.burn_in=5",
            "simulation.realisations=4",
        ],
        cwd=tmp,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr
    return tmp


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_readme_python_recipes_run_as_written(quickstart_store):
    blocks = _python_blocks()
    assert len(blocks) >= 2
    script = quickstart_store / "recipes.py"
    script.write_text("\n".join(blocks))
    p = subprocess.run(
        [sys.executable, "-W", "error::DeprecationWarning", str(script)],
        cwd=quickstart_store,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert (quickstart_store / "quickstart.nc").is_file()
