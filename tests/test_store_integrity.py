"""Nothing a resume trusts goes unchecked: metadata, coordinates, masks and input files.

Each case damages a copy of one real finished store (a small noise sweep on the five-bus
case file, written by ``gridnoise run``), then runs ``gridnoise run`` on it again through
the CLI entry point: the store is either repaired, after which it holds the same bits as
the undisturbed store (every variable, coordinate and attribute), or refused with one
line and exit code 2 and left as it was. ``gridnoise verify`` names the damage first.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import textwrap
from pathlib import Path

import pytest
import xarray as xr
import zarr

from gridnoise.cli import main
from sweep import read_runs
from sweep.testing import assert_stores_equal

DATA = Path(__file__).parent / "data"
MACHINES = "bus,m,d\n10,1.0,0.5\n20,1.5,0.6\n30,2.0,0.7\n40,1.0,0.8\n50,1.2,0.5\n"
CONFIG = textwrap.dedent("""\
    name: integrity
    seed: 11
    grid: {{file: {case}}}
    inertia:
      - {{profile: file, path: {machines}}}
    noise: {{model: levy, sigma: 0.02, skewness: -0.5, kurtosis: 2.0, tau0: [0.5, 1.0]}}
    sources: {{n_sources: [1, 2], placements: 1}}
    simulation: {{dt: 0.01, duration: 2.0, burn_in: 0.5, realisations: 2}}
    """)
N_JOBS = 4


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """The config and the files it names, in a folder of their own."""
    root = tmp_path_factory.mktemp("inputs")
    shutil.copyfile(DATA / "case5_traps.m", root / "case5.m")
    (root / "machines.csv").write_text(MACHINES)
    text = CONFIG.format(case=root / "case5.m", machines=root / "machines.csv")
    (root / "sweep.yaml").write_text(text)
    return root


def _run(inputs: Path, store: Path, address: str, capsys) -> tuple[int, str, str]:
    config = str(inputs / "sweep.yaml")
    rc = main(["run", config, "-o", str(store), "--scheduler", address, "--no-progress"])
    out = capsys.readouterr()
    return rc, out.out, out.err


def _verify(store: Path, capsys) -> tuple[int, list[str], str]:
    rc = main(["verify", str(store)])
    out = capsys.readouterr()
    return rc, out.out.strip().splitlines(), out.err


@pytest.fixture(scope="module")
def reference(inputs, address, tmp_path_factory) -> Path:
    """The undisturbed finished store."""
    store = tmp_path_factory.mktemp("ref") / "ref.zarr"
    config = str(inputs / "sweep.yaml")
    rc = main(["run", config, "-o", str(store), "--scheduler", address, "--no-progress"])
    assert rc == 0
    return store


@pytest.fixture
def store(reference, tmp_path) -> Path:
    """A copy of the finished store, to damage."""
    copy = tmp_path / "s.zarr"
    shutil.copytree(reference, copy)
    return copy


def _tree(path: Path) -> dict[str, str]:
    """Every file of a store and its SHA-256: what 'left as it was' compares."""
    return {
        p.relative_to(path).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }


def _same_as_reference(store: Path, reference: Path) -> None:
    assert_stores_equal(store, reference)  # every variable and attribute, bitwise
    with_meta = xr.open_zarr(store, consolidated=True).load()
    without = xr.open_zarr(store, consolidated=False).load()
    xr.testing.assert_identical(with_meta, xr.open_zarr(reference).load())
    xr.testing.assert_identical(without, with_meta)


def _flip_bit(path: Path, at: float, bit: int = 0) -> None:
    data = bytearray(path.read_bytes())
    data[int(len(data) * at)] ^= 1 << bit
    path.write_bytes(bytes(data))


def _damage(path: Path, how: str) -> None:
    if how == "deleted":
        path.unlink()
    elif how == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        _flip_bit(path, 0.5)


def _chunk(store: Path, name: str) -> Path:
    return next(p for p in sorted((store / name / "c").rglob("*")) if p.is_file())


# ------------------------------------------------------------ nothing removed on resume


def test_a_resume_rebuilds_a_deleted_array_document_and_recomputes_a_deleted_chunk(
    inputs, address, reference, store, capsys, caplog
):
    (store / "variance" / "zarr.json").unlink()
    _chunk(store, "skewness").unlink()
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0, err
    assert f"{N_JOBS} computed" in out and f"{N_JOBS} of them were done but damaged" in out
    assert "variance/zarr.json: missing; rebuilt from the consolidated copy" in caplog.text
    _same_as_reference(store, reference)
    rc, out, err = _run(inputs, store, address, capsys)  # and again: nothing left to do
    assert rc == 0 and "0 computed" in out, err
    assert _verify(store, capsys)[0] == 0


def test_a_broken_array_document_beside_an_intact_copy_does_not_wedge_the_store(
    inputs, address, reference, store, capsys
):
    doc = store / "skewness" / "zarr.json"
    doc.write_text(doc.read_text()[:-20])
    _chunk(store, "skewness").unlink()  # so that the resume has work to do
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0, err
    _same_as_reference(store, reference)


@pytest.mark.parametrize("how", ["deleted", "truncated", "bit-flipped"])
@pytest.mark.parametrize("name", ["variance", "done"])
def test_a_damaged_array_document_is_rebuilt_so_the_store_opens_without_consolidation(
    inputs, address, reference, store, capsys, caplog, name, how
):
    doc = store / name / "zarr.json"
    if how == "bit-flipped":  # inside a value: still JSON, another document
        text = doc.read_text()
        at = text.index('"dimension_names"') + len('"dimension_names": [\n    "') + 1
        doc.write_bytes(text[:at].encode() + bytes([ord(text[at]) ^ 1]) + text[at + 1 :].encode())
    else:
        _damage(doc, how)
    rc, lines, _ = _verify(store, capsys)
    assert rc == 1 and lines[0].startswith(f"{name}/zarr.json: ")
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0, err
    assert f"{name}/zarr.json: " in caplog.text and "rebuilt from" in caplog.text
    _same_as_reference(store, reference)
    assert _verify(store, capsys)[0] == 0


def test_a_deleted_run_log_document_is_rebuilt(inputs, address, reference, store, capsys):
    (store / "_sweep" / "zarr.json").unlink()
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0, err
    _same_as_reference(store, reference)
    assert len(read_runs(store)) == len(read_runs(reference))  # from the consolidated copy
    xr.open_zarr(store, group="_sweep", consolidated=False)


# ------------------------------------------------------------ the root document


@pytest.mark.parametrize("at", [0.1, 0.5, 0.9])
def test_one_bit_flipped_in_the_root_document_is_repaired(
    inputs, address, reference, store, capsys, at
):
    _flip_bit(store / "zarr.json", at, bit=1)
    assert _verify(store, capsys)[1][0].startswith("zarr.json: ")
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0 and "0 computed" in out, err
    _same_as_reference(store, reference)


def test_an_edited_config_attribute_is_restored_not_trusted(
    inputs, address, reference, store, capsys
):
    """Valid JSON, fingerprints kept, another sigma: the store must not describe it."""
    root = json.loads((store / "zarr.json").read_text())
    edited = root["attributes"]["config"].replace("sigma: 0.02", "sigma: 0.05")
    assert edited != root["attributes"]["config"]
    root["attributes"]["config"] = edited
    root["consolidated_metadata"]["metadata"]["variance"]["attributes"]["units"] = "rad"
    (store / "zarr.json").write_text(json.dumps(root, indent=2))
    assert main(["show", str(store)]) == 0
    assert "damaged zarr.json: differs from the manifest" in capsys.readouterr().out
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0, err
    assert "sigma: 0.02" in xr.open_zarr(store).attrs["config"]
    _same_as_reference(store, reference)


def test_a_store_whose_identity_cannot_be_told_is_refused_and_left_as_it_was(
    inputs, address, reference, store, capsys
):
    (store / "zarr.json").write_text("{")
    (store / "_sweep" / "manifest.json").unlink()
    before = _tree(store)
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 2
    (line,) = err.strip().splitlines()
    assert line.startswith("gridnoise: error: ") and "cannot be told" in line
    assert "nothing was changed" in line
    assert _tree(store) == before
    assert _verify(store, capsys)[0] == 2
    rc = main(["run", str(inputs / "sweep.yaml"), "-o", str(store), "--scheduler", address,
               "--no-progress", "--overwrite"])  # fmt: skip
    assert rc == 0
    assert_stores_equal(store, reference, check_attrs=False)


# ------------------------------------------------------------ coordinates and masks


@pytest.mark.parametrize("name, how", [("tau0", "deleted"), ("node", "bit-flipped")])
def test_a_damaged_coordinate_chunk_is_rebuilt_with_the_right_values(
    inputs, address, reference, store, capsys, caplog, name, how
):
    chunk = store / name / "c" / "0"
    _damage(chunk, how)
    rc, lines, _ = _verify(store, capsys)
    what = "missing" if how == "deleted" else "differs from the manifest"
    assert rc == 1 and lines == [f"{name}/c/0: {what}"]
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0 and "0 computed" in out, err
    assert f"{name}: coordinate values damaged; rebuilt" in caplog.text
    _same_as_reference(store, reference)


def test_a_failed_mask_forced_all_true_is_rederived_from_the_data(
    inputs, address, reference, store, capsys
):
    group = zarr.open_group(str(store), mode="r+")
    group["failed"][...] = True
    rc, lines, _ = _verify(store, capsys)
    assert rc == 1 and lines[0].startswith("failed/c/") and "differs from the manifest" in lines[0]
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0, err
    assert f"{N_JOBS}/{N_JOBS} jobs done, 0 failed (0 computed" in out
    _same_as_reference(store, reference)


def test_a_done_mask_cleared_is_rederived_and_nothing_recomputed(
    inputs, address, reference, store, capsys
):
    group = zarr.open_group(str(store), mode="r+")
    group["done"][...] = False
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0 and "(0 computed" in out, err
    _same_as_reference(store, reference)


# ------------------------------------------------------------ gridnoise verify


def test_verify_passes_a_sound_store_and_refuses_what_is_not_one(reference, tmp_path, capsys):
    rc, lines, err = _verify(reference, capsys)
    assert rc == 0 and len(lines) == 1 and lines[0].endswith("chunks verified)"), err
    (tmp_path / "folder").mkdir()
    (tmp_path / "file.zarr").write_text("x")
    for path in (tmp_path / "folder", tmp_path / "file.zarr", tmp_path / "missing.zarr"):
        rc, lines, err = _verify(path, capsys)
        assert rc == 2 and lines == []
        assert err.strip() == f"gridnoise: error: {path}: not a sweep store"


def test_verify_names_each_damaged_part_one_line_each_and_changes_nothing(store, capsys):
    (store / "variance" / "zarr.json").unlink()
    (store / "tau0" / "c" / "0").unlink()
    _flip_bit(_chunk(store, "skewness"), 0.5)
    before = _tree(store)
    rc, lines, err = _verify(store, capsys)
    assert rc == 1
    assert lines[:2] == ["variance/zarr.json: missing", "tau0/c/0: missing"]
    assert len(lines) == 3 and lines[2].startswith("skewness/c/") and "unreadable" in lines[2]
    assert "3 damaged" in err
    assert _tree(store) == before


# ------------------------------------------------------------ input files


@pytest.mark.parametrize("name", ["case5.m", "machines.csv"])
def test_a_resume_refuses_an_edited_input_file_naming_it(inputs, address, tmp_path, capsys, name):
    folder = tmp_path / "inputs"
    shutil.copytree(inputs, folder)
    text = (folder / "sweep.yaml").read_text().replace(str(inputs), str(folder))
    (folder / "sweep.yaml").write_text(text)
    store = tmp_path / "e.zarr"
    assert _run(folder, store, address, capsys)[0] == 0
    edited = folder / name
    if name == "case5.m":  # one reactance
        text = edited.read_text()
        assert "\t30\t40\t0.01\t0.20" in text
        edited.write_text(text.replace("\t30\t40\t0.01\t0.20", "\t30\t40\t0.01\t0.25"))
    else:  # one machine's inertia
        edited.write_text(MACHINES.replace("20,1.5,0.6", "20,1.6,0.6"))
    _chunk(store, "skewness").unlink()  # work to do: the edited file would be used
    before = _tree(store)
    rc, out, err = _run(folder, store, address, capsys)
    assert rc == 2
    (line,) = err.strip().splitlines()
    assert line.startswith(f"gridnoise: error: {edited} was edited since the store ")
    assert line.endswith("; rerun with --overwrite or restore it")
    assert _tree(store) == before
    attrs = xr.open_zarr(store).attrs
    assert str(edited) in json.loads(attrs["sweep_inputs"])


# ------------------------------------------------------------ stores older than manifests


def _make_legacy(store: Path) -> None:
    """As a store written before manifests and input digests: no manifest, no attributes."""
    (store / "_sweep" / "manifest.json").unlink()
    root = json.loads((store / "zarr.json").read_text())
    for key in ("sweep_manifest", "sweep_inputs"):
        del root["attributes"][key]
    (store / "zarr.json").write_text(json.dumps(root, indent=2))


def test_a_store_older_than_manifests_opens_resumes_and_gets_one(
    inputs, address, reference, store, capsys
):
    _make_legacy(store)
    rc, lines, err = _verify(store, capsys)
    assert rc == 0 and "no manifest (a store written before manifests)" in err
    assert main(["show", str(store)]) == 0
    assert "jobs: 4 total, 4 done, 0 failed, 0 pending" in capsys.readouterr().out
    _chunk(store, "skewness").unlink()
    rc, out, err = _run(inputs, store, address, capsys)
    assert rc == 0 and f"{N_JOBS} computed" in out, err
    assert (store / "_sweep" / "manifest.json").is_file()
    _same_as_reference(store, reference)  # the attributes it lacked are recorded now
    assert _verify(store, capsys)[0] == 0
