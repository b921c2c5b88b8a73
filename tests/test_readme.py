"""The README and the documentation say what the commands do: the README opens with the
commands that work on a fresh machine, its config is the quickstart's, the reference
tables match the commands' output, and every Python recipe runs on a real store."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from gridnoise.cli import _parser, main
from gridnoise.config import parse_config
from gridnoise.jobs import fingerprint

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
DOCS = REPO / "docs"


def _section(title: str, text: str = README) -> str:
    """A ``## title`` section, or a page's whole text for its ``# title``."""
    if text.startswith(f"# {title}\n"):
        start = 0
    else:
        start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else None]


def _table(text: str) -> list[list[str]]:
    rows = [line for line in text.splitlines() if line.startswith("|")]
    return [[c.strip() for c in re.split(r"(?<!\\)\|", r)[1:-1]] for r in rows[2:]]


def test_grids_table_is_what_gridnoise_grids_prints(capsys):
    assert main(["grids"]) == 0
    table = capsys.readouterr().out.split("\n\n")[0].splitlines()
    printed = {line.split()[0]: line.split()[1:5] for line in table[1:]}
    page = (DOCS / "grids.md").read_text()
    readme = {row[0].strip("`"): row[1:5] for row in _table(_section("Grids", page))}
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
    page = (DOCS / "cli.md").read_text()
    commands = {
        re.match(r"`gridnoise (\w+)", row[0]).group(1)
        for row in _table(_section("Command line", page))
    }
    sub = next(a for a in _parser()._actions if a.dest == "command")
    assert commands == set(sub.choices)


def test_readme_cites_the_paper_not_a_folder():
    assert "arXiv:2203.00590" in README and "shared/reference" not in README
    assert "pip install -e '.[notebooks]'" in README


def _blocks(lang: str, text: str = README) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


def test_the_readme_opens_with_the_install_and_quickstart_and_the_test_commands():
    venv = "python3 -m venv .venv && . .venv/bin/activate && "
    first, second = _blocks("bash")[:2]
    assert first.strip() == venv + "pip install -e . && gridnoise run configs/quickstart.yaml"
    assert second.strip() == venv + "pip install -e '.[test]' && pytest"
    assert README.index(first) < README.index("\n## ")  # above the first section


def test_the_readme_states_the_python_version_pyproject_requires():
    required = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["requires-python"]
    assert required == ">=3.11"
    assert "Python ≥ 3.11" in _section("Install")


def test_the_readme_is_a_manual_of_at_most_300_lines():
    assert len(README.splitlines()) <= 300
    titles = re.findall(r"^## (.+)$", README, flags=re.M)
    for task in ("Run a sweep", "Inspect and query a store", "Make a report", "own config"):
        assert any(task in t for t in titles), task
    assert any("cluster" in t for t in titles)


def test_the_readme_config_is_the_quickstart_config():
    """The README's example config is configs/quickstart.yaml's: same results, same store."""
    (block,) = _blocks("yaml", _section("Quickstart"))
    shown = parse_config(block)
    shipped = parse_config((REPO / "configs/quickstart.yaml").read_text())
    assert shown == shipped
    assert fingerprint(shown) == fingerprint(shipped)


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


def _run_blocks(blocks: list[str], where: Path, name: str) -> None:
    script = where / name
    script.write_text("\n".join(blocks))
    p = subprocess.run(
        [sys.executable, "-W", "error::DeprecationWarning", str(script)],
        cwd=where,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr


def test_readme_python_recipes_run_as_written(quickstart_store):
    blocks = _blocks("python")
    assert len(blocks) >= 2
    (quickstart_store / "quickstart.nc").unlink(missing_ok=True)
    _run_blocks(blocks, quickstart_store, "readme_recipes.py")
    assert (quickstart_store / "quickstart.nc").is_file()


@pytest.mark.parametrize("page", ["dataset.md", "paper.md"])
def test_the_documentation_python_recipes_run_as_written(quickstart_store, page):
    blocks = _blocks("python", (DOCS / page).read_text())
    assert blocks, f"docs/{page} has no Python recipe"
    _run_blocks(blocks, quickstart_store, f"{page}.py")
