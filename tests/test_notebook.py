"""notebooks/explore.ipynb runs from the README's command as written, on real stores the
test writes (``gridnoise run``), found by relative and absolute paths.

The command runs in a shell in a folder laid out like a clone (``notebooks/explore.ipynb``
copied there), so that the kernel starts in ``notebooks/`` as nbconvert starts it, while
the shell's folder holds the store: ``cd FOLDER && jupyter nbconvert --to notebook
--execute notebooks/explore.ipynb``.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest

from gridnoise.cli import main

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK = REPO / "notebooks" / "explore.ipynb"
DATA = Path(__file__).parent / "data"
#: README: the notebook's command, run from the folder that holds quickstart.zarr.
COMMAND = "jupyter nbconvert --to notebook --execute {notebook}"

SMALL = textwrap.dedent(f"""\
    name: small
    seed: 5
    grid: {{file: {DATA / "case6_balanced.m"}}}
    inertia:
      - {{profile: homogeneous, m: 1.0, d: 0.5}}
      - {{profile: realistic}}
    noise: {{model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5, 5.0]}}
    sources: {{nodes: [[1], [4], [1, 6], [4, 6]]}}
    simulation: {{dt: 0.01, duration: 30.0, burn_in: 2.0, realisations: 4}}
    """)


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """``(simulated, theory_only)`` stores of two profiles, two τ0 and M = 1, 2."""
    tmp = tmp_path_factory.mktemp("stores")
    cfg = tmp / "small.yaml"
    cfg.write_text(SMALL)
    out = tmp / "simulated.zarr", tmp / "theory.zarr"
    for store, extra in zip(out, ([], ["simulation=false"]), strict=True):
        argv = ["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress", *extra]
        assert main(argv) == 0
    return out


def _clone_like(folder: Path) -> Path:
    """A folder laid out like the repository, as far as the notebook's command sees it."""
    (folder / "notebooks").mkdir(parents=True)
    shutil.copy(NOTEBOOK, folder / "notebooks" / NOTEBOOK.name)
    return folder


def _run_readme_command(
    folder: Path, store: str | None, notebook: str = "notebooks/explore.ipynb"
) -> subprocess.CompletedProcess:
    """The README's command in a shell started in ``folder`` (which sets PWD, as a user's
    shell does), with ``GRIDNOISE_STORE=store`` unless None."""
    env = {k: v for k, v in os.environ.items() if k not in ("GRIDNOISE_STORE", "PWD")}
    env.update(MPLBACKEND="Agg", PYTHONPATH=os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]))
    if store is not None:
        env["GRIDNOISE_STORE"] = store
    jupyter = f"{shlex.quote(sys.executable)} -m {COMMAND.format(notebook=notebook)}"
    return subprocess.run(
        ["bash", "-c", f"cd {shlex.quote(str(folder))} && {jupyter}"],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def _outputs(clone: Path) -> str:
    nb = nbformat.read(clone / "notebooks" / "explore.nbconvert.ipynb", as_version=4)
    return "\n".join(
        str(out.get("text", "")) + str(out.get("data", {}).get("text/plain", ""))
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
    )


def test_notebook_is_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None


def test_the_readme_command_finds_quickstart_zarr_in_the_folder_it_runs_in(stores, tmp_path):
    folder = _clone_like(tmp_path / "clone")
    shutil.copytree(stores[0], folder / "quickstart.zarr")  # the default store's name
    done = _run_readme_command(folder, None)
    assert done.returncode == 0, done.stderr[-3000:]
    text = _outputs(folder)
    assert f"store: {folder / 'quickstart.zarr'}" in text
    # every profile, selected by its name
    assert "ds.sel(inertia='homogeneous') -> 'homogeneous(m=1.0,d=0.5)'" in text
    assert "ds.sel(inertia='realistic') -> 'realistic'" in text
    assert "jobs done: 16 of 16, failed: 0" in text
    for entry in ("homogeneous(m=1.0,d=0.5), M = 1: decay_length", "realistic, M = 1: decay"):
        assert entry in text
    assert "slope_ci_low" in text and "fraction_within" in text


def test_the_readme_command_reads_relative_and_absolute_store_paths(stores, tmp_path):
    """A relative path from the folder the command runs in, wherever the notebook is."""
    clone, elsewhere = _clone_like(tmp_path / "clone"), tmp_path / "work"
    shutil.copytree(stores[1], elsewhere / "runs" / "theory.zarr")
    notebook = "../clone/notebooks/explore.ipynb"
    relative = _run_readme_command(elsewhere, "runs/theory.zarr", notebook)
    assert relative.returncode == 0, relative.stderr[-3000:]
    assert f"store: {elsewhere / 'runs' / 'theory.zarr'}" in _outputs(clone)
    absolute = _run_readme_command(elsewhere, str(stores[1]), notebook)
    assert absolute.returncode == 0, absolute.stderr[-3000:]
    text = _outputs(clone)
    assert f"store: {stores[1]}" in text and "theory-only store: nothing to compare" in text
    assert "realistic, M = 1: decay_length" in text


def test_without_a_store_the_notebook_says_to_run_the_quickstart(tmp_path):
    folder = _clone_like(tmp_path / "clone")
    done = _run_readme_command(folder, None)
    assert done.returncode != 0
    assert f"no gridnoise store 'quickstart.zarr' (looked for {folder / 'quickstart.zarr'}" in (
        done.stderr
    )
    assert "run `gridnoise run configs/quickstart.yaml` first" in done.stderr
