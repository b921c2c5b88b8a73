"""notebooks/explore.ipynb runs against a small store written by the test (nbclient)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from gridnoise.analysis import synthetic_dataset

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "explore.ipynb"


def test_notebook_is_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None


@pytest.mark.parametrize("simulation", [True, False], ids=["simulation", "theory-only"])
def test_notebook_executes_on_a_store(tmp_path, monkeypatch, simulation):
    store = tmp_path / "small.zarr"
    synthetic_dataset(
        shape=(3, 4), n_sources=(1, 2, 4), placements=2, simulation=simulation
    ).to_zarr(store)
    monkeypatch.setenv("GRIDNOISE_STORE", str(store))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(
        nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    text = "\n".join(
        str(out.get("text", "")) + str(out.get("data", {}).get("text/plain", ""))
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
    )
    assert "inertia 'homogeneous', M = 1, tau0 = [0.05, 5.0] s" in text
    assert "decay_length" in text
    assert ("fraction_within" in text) == simulation
    assert ("theory-only store: nothing to compare" in text) != simulation
