"""Paths in a config are read from the config file's folder, whatever the current folder:
the grid file and an inertia CSV, in the client and in the worker processes; a missing file
is one line naming the absolute path looked at; a path given on the command line is read
from the current folder; the fingerprint keeps the path as spelt."""

from __future__ import annotations

import textwrap
from pathlib import Path

import xarray as xr

from gridnoise.cli import main
from gridnoise.config import load_config, parse_config
from gridnoise.jobs import fingerprint

DATA = Path(__file__).parent / "data"
CASE = DATA / "case6_balanced.m"

CONFIG = textwrap.dedent("""\
    name: paths
    seed: 2
    grid: {file: grids/case6.m}
    inertia:
      - {profile: file, path: machines.csv}
    noise: {model: levy, sigma: 0.05, skewness: 0.5, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1], placements: 2}
    simulation: false
    """)
MACHINES = "bus,m,d\n" + "".join(f"{b},{1 + b / 10},0.5\n" for b in range(1, 7))


def _project(tmp_path: Path) -> Path:
    """``project/paths.yaml`` beside ``project/grids/case6.m`` and ``project/machines.csv``."""
    project = tmp_path / "project"
    (project / "grids").mkdir(parents=True)
    (project / "grids" / "case6.m").write_text(CASE.read_text())
    (project / "machines.csv").write_text(MACHINES)
    (project / "paths.yaml").write_text(CONFIG)
    (tmp_path / "elsewhere").mkdir()
    return project / "paths.yaml"


def test_a_run_from_another_folder_reads_the_files_beside_the_config(tmp_path, monkeypatch):
    config = _project(tmp_path)
    monkeypatch.chdir(tmp_path / "elsewhere")  # neither grids/ nor machines.csv here
    store = tmp_path / "paths.zarr"
    assert main(["run", str(config), "-o", str(store), "--workers", "1", "--no-progress"]) == 0
    ds = xr.open_zarr(store)
    assert bool(ds.done.all())
    assert ds.node.values.tolist() == [1, 2, 3, 4, 5, 6]
    assert ds.inertia.values.tolist() == ["file(path=machines.csv)"]  # the label as spelt
    assert ds.attrs["config"] == CONFIG  # the store keeps the config as written


def test_a_missing_file_names_the_absolute_path_it_looked_at(tmp_path, monkeypatch, capsys):
    config = _project(tmp_path)
    config.write_text(CONFIG.replace("grids/case6.m", "grids/missing.m"))
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert main(["config", "../project/paths.yaml"]) == 2  # a relative config path too
    missing = tmp_path / "project" / "grids" / "missing.m"
    assert capsys.readouterr().err.strip() == (
        f"gridnoise: error: case file {str(missing)!r} does not exist"
    )


def test_an_inertia_file_missing_names_the_absolute_path(tmp_path, monkeypatch, capsys):
    config = _project(tmp_path)
    (config.parent / "machines.csv").unlink()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert main(["config", str(config)]) == 2
    err = capsys.readouterr().err
    assert f"inertia.0: {config.parent / 'machines.csv'}: cannot read the file" in err


def test_a_path_given_on_the_command_line_is_read_from_the_current_folder(
    tmp_path, monkeypatch, capsys
):
    config = _project(tmp_path)
    here = tmp_path / "elsewhere"
    (here / "mine.m").write_text(CASE.read_text())
    monkeypatch.chdir(here)
    assert main(["config", str(config), "grid.file=mine.m"]) == 0
    assert f"file: {here / 'mine.m'}" in capsys.readouterr().out
    assert main(["config", str(config), "grid.file=case6.m"]) == 2  # not beside the config
    assert str(here / "case6.m") in capsys.readouterr().err


def test_the_fingerprint_keeps_a_relative_path_as_spelt(tmp_path, monkeypatch):
    config = _project(tmp_path)
    cfg, _ = load_config(config)
    assert cfg.grid.path == config.parent / "grids" / "case6.m"
    assert cfg.inertia[0].params()["path"] == config.parent / "machines.csv"
    assert str(cfg.grid.file) == "grids/case6.m"
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert fingerprint(cfg) == fingerprint(parse_config(CONFIG))  # the folder does not count
