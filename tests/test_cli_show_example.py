"""``gridnoise show`` is short by default (``--config`` adds the config's text), and the
shipped configs are package data: ``gridnoise example`` lists and writes them, a written one
validates where it lands, and a built wheel carries them."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

from gridnoise.cli import main
from gridnoise.example_configs import describe, example_names

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data"

CONFIG = textwrap.dedent("""\
    # a theory-only sweep on a six-bus file
    name: shown
    seed: 4
    grid: {file: case6.m}
    inertia: [{profile: homogeneous, m: 1.0, d: 0.5}]
    noise: {model: levy, sigma: 0.05, skewness: 0.5, kurtosis: 2.0, tau0: [0.5, 5.0]}
    sources: {n_sources: [1, 2], placements: 2}
    simulation: false
    """)


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("show")
    (folder / "case6.m").write_text((DATA / "case6_balanced.m").read_text())
    (folder / "shown.yaml").write_text(CONFIG)
    out = folder / "shown.zarr"
    assert main(["run", str(folder / "shown.yaml"), "-o", str(out), "--workers", "1"]) == 0
    return out


def test_show_is_short_and_says_jobs_axes_and_grid(store, capsys):
    capsys.readouterr()
    assert main(["show", str(store)]) == 0
    out = capsys.readouterr().out
    assert "jobs: 8 total, 8 done, 0 failed, 0 pending" in out
    assert "tau0 (2) [s]: 0.5, 5.0" in out and "n_sources (2) [1]: 1, 2" in out
    assert "  grid: case6" in out and "  seed: 4" in out
    assert f"config: 8 lines (gridnoise show {store} --config)" in out
    assert "a theory-only sweep" not in out  # the config's text is not printed
    assert "variables:" in out and "theory_kurtosis" not in out  # nor every variable
    assert len(out.splitlines()) <= 30


def test_show_config_prints_the_whole_config_text_too(store, capsys):
    capsys.readouterr()
    assert main(["show", str(store), "--config"]) == 0
    out = capsys.readouterr().out
    assert "jobs: 8 total, 8 done" in out
    assert "config: |\n" + textwrap.indent(CONFIG, "  ") in out + "\n"


def test_example_lists_every_shipped_config_with_a_line_from_its_header(capsys):
    assert main(["example"]) == 0
    lines = capsys.readouterr().out.splitlines()
    shipped = sorted(p.stem for p in (REPO / "configs").glob("*.yaml"))
    assert [line.split()[0] for line in lines] == shipped == example_names()
    assert describe("quickstart") == "gridnoise quickstart: a small sweep on the IEEE 118-bus grid."
    assert all(len(line.split(None, 1)) == 2 for line in lines)  # every one described


def test_an_example_is_written_here_refused_twice_and_validates(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["example", "quickstart"]) == 0
    written = tmp_path / "quickstart.yaml"
    assert written.read_text() == (REPO / "configs" / "quickstart.yaml").read_text()
    capsys.readouterr()
    written.write_text(written.read_text() + "# mine\n")
    assert main(["example", "quickstart"]) == 2
    assert capsys.readouterr().err.strip() == (
        f"gridnoise: error: {written} exists; not overwritten (remove it or give -o)"
    )
    assert written.read_text().endswith("# mine\n")  # untouched
    assert main(["example", "figS2", "-o", str(tmp_path / "mine.yaml")]) == 0
    assert (tmp_path / "mine.yaml").read_text().startswith("# Supplement Fig. S2")
    assert main(["example", "nope"]) == 2
    assert "no example 'nope'; shipped: berry-esseen" in capsys.readouterr().err
    assert main(["config", "quickstart.yaml"]) == 0  # validated against its grid, here


def _source_copy(tmp_path: Path) -> Path:
    """The repository's tracked files (links kept as links), where a build may litter."""
    listed = subprocess.run(
        ["git", "ls-files", "-z"], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout
    out = tmp_path / "src"
    for name in filter(None, listed.split("\0")):
        source, target = REPO / name, out / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_symlink():
            target.symlink_to(os.readlink(source))
        elif source.is_file():
            shutil.copy2(source, target)
    return out


def test_a_built_wheel_carries_the_shipped_configs(tmp_path):
    source = _source_copy(tmp_path)
    assert (source / "gridnoise" / "examples").is_symlink()
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(source)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stderr[-2000:]
    (wheel,) = tmp_path.glob("gridnoise-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {f"gridnoise/examples/{p.name}" for p in (REPO / "configs").glob("*.yaml")}
    assert len(shipped) >= 20 and shipped <= names
    assert "gridnoise/example_configs.py" in names
