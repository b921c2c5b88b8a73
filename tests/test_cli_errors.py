"""Every user mistake: one line ``gridnoise: error: ...``, exit code 2, and nothing written.

One row per reproduction of issues #15 and #17 (bad configs, bad case files, bad command
lines, non-stores), each driven through the real CLI entry point.
"""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from cli_helpers import files_under, one_error_line
from test_cli import GOOD  # a small valid sweep on case118

from gridnoise.cli import main

DATA = Path(__file__).parent / "data"
CASE5 = (DATA / "case5_traps.m").read_text()


def _sub(old: str, new: str, text: str = GOOD) -> str:
    assert old in text, old
    return text.replace(old, new)


def _case_file(name: str, text: str):
    """A hand-made variant of tests/data/case5_traps.m, written into the test's folder."""

    def write(tmp: Path) -> Path:
        path = tmp / "inputs" / f"{name}.m"
        path.write_text(text.replace("function mpc = case5_traps", f"function mpc = {name}"))
        return path

    return write


_BUS50 = "\t50\t1\t30\t5\t0\t0\t1\t1\t0\t230\t1\t1.1\t0.9;\n"
_BR = {
    k: f"\t{k[0]}0\t{k[1]}0\t0.01\t{x}\t0\t0\t0\t0\t{tap}\t{sh}\t1\t-360\t360;\n"
    for k, x, tap, sh in (("34", "0.20", 0, 0), ("51", "0.30", 0, 0))
}
ISOLATED = _case_file("isolated", _sub(_BUS50, _BUS50 + _BUS50.replace("\t50\t", "\t60\t"), CASE5))
ISLANDS = _case_file("islands", _sub(_BR["34"], "", _sub(_BR["51"], "", CASE5)))
NO_GEN = _case_file("nogen", re.sub(r"mpc\.gen = \[.*?\];", "mpc.gen = [\n];", CASE5, flags=re.S))
NAN_X = _case_file("nanx", _sub("\t30\t40\t0.01\t0.20", "\t30\t40\t0.01\tNaN", CASE5))
BASE_0 = _case_file("base0", _sub("mpc.baseMVA = 100", "mpc.baseMVA = 0", CASE5))
BASE_NAN = _case_file("basenan", _sub("mpc.baseMVA = 100", "mpc.baseMVA = NaN", CASE5))
BASE_NEG = _case_file("baseneg", _sub("mpc.baseMVA = 100", "mpc.baseMVA = -100", CASE5))
HALF_BUS = _case_file("halfbus", _sub("\t20\t1\t60", "\t20.5\t1\t60", CASE5))
NO_SLACK = _case_file("noslack", _sub("\t10\t3\t0", "\t10\t2\t0", CASE5))
GENS_OUT = _case_file(
    "gensout", _sub("\t100\t1\t250", "\t100\t0\t250", _sub("\t100\t1\t150", "\t100\t0\t150", CASE5))
)
_ALIASES = "".join(  # each level ten aliases of the one before: 10^7 values from 7 lines
    f"  {k}: &{k} [{', '.join([f'*{p}'] * 10)}]\n" for p, k in zip("abcdef", "bcdefg", strict=True)
)


def _grid(spec) -> callable:
    """A config on the grid ``spec(tmp)`` (a case file written for the test)."""

    def text(tmp: Path) -> str:
        return _sub("{case: case118}", "{file: " + str(spec(tmp)) + "}")

    return text


def _inertia_csv(body: str):
    def text(tmp: Path) -> str:
        path = tmp / "inputs" / "machines.csv"
        path.write_text(body)
        return _sub(
            "{profile: homogeneous, m: 1.0, d: 0.5}", "{profile: file, path: " + str(path) + "}"
        )

    return text


def _folder(tmp: Path) -> Path:
    (tmp / "inputs" / "somedir").mkdir(exist_ok=True)
    return tmp / "inputs" / "somedir"


def _folder_m(tmp: Path) -> Path:
    (tmp / "inputs" / "dir.m").mkdir(exist_ok=True)
    return tmp / "inputs" / "dir.m"


CONFIGS = [
    (
        "duration not whole steps",
        _sub("dt: 0.01, duration: 20.0", "dt: 0.03, duration: 20.0"),
        "simulation.duration: 20 s is not a whole number of steps of dt = 0.03 s (e.g. 19.98 or 20.01)",
    ),
    (
        "burn-in not whole steps",
        _sub("burn_in: 5.0", "burn_in: 5.005"),
        "simulation.burn_in: 5.005 s is not a whole number of steps of dt = 0.01 s",
    ),
    (
        "step longer than the run",
        _sub("dt: 0.01", "dt: 30.0, scheme: stiff"),
        "simulation.dt: 30 s must be shorter than duration (20 s)",
    ),
    (
        "stiff step resolving nothing",
        _sub(
            "dt: 0.01, duration: 20.0, burn_in: 5.0",
            "dt: 30.0, scheme: stiff, duration: 300.0, burn_in: 60.0",
        ),
        "simulation.dt: 30 s is more than 20× the accuracy step 0.01 s of the dynamics",
    ),
    (
        "tau0 below the numerics' range",
        _sub("tau0: [0.5]", "tau0: [1.0e-300]"),
        "noise.tau0: 1e-300 s is outside 1e-09..1e+09 s",
    ),
    (
        "tau0 above the numerics' range",
        _sub("tau0: [0.5]", "tau0: [0.5, 1.0e+300]"),
        "noise.tau0: 1e+300 s is outside 1e-09..1e+09 s",
    ),
    (
        "Lévy jumps per step",
        _sub("tau0: [0.5]", "tau0: [1.0e-5]"),
        "noise.tau0: 1e-05 s with kurtosis 2 needs 500 jumps per step of dt = 0.01 s",
    ),
    (
        "cumulant rates overflowing",
        _sub(
            "sigma: 0.05, skewness: -0.5, kurtosis: 2.0",
            "sigma: 100.0, skewness: -0.5, kurtosis: 1.0e300",
        ),
        "noise: the cumulant rates c_p = p kappa_p/tau0 overflow at tau0 = 0.5 s",
    ),
    (
        "sigma overflowing",
        _sub("sigma: 0.05", "sigma: 1.0e300"),
        "noise.sigma: 1e+300 pu exceeds 1000 pu",
    ),
    ("infinite inertia", _sub("m: 1.0", "m: .inf"), "inertia.0.m: Input should be a finite number"),
    ("NaN damping", _sub("d: 0.5", "d: .nan"), "inertia.0.d: Input should be a finite number"),
    (  # the theory's (d/2m)^2 overflowed (found by test_fuzz_cli's slow test)
        "damping overflowing",
        _sub("d: 0.5", "d: 1.0e+300"),
        "inertia.0.d: 1e+300 pu s exceeds 1e+12 pu s, far past any machine",
    ),
    (
        "inertia overflowing",
        _sub("m: 1.0", "m: 1.0e+13"),
        "inertia.0.m: 1e+13 pu s^2 exceeds 1e+12",
    ),
    (
        "merge leaving one bus",
        _sub("{case: case118}", "{case: case118, merge_below: 1.0e6}"),
        "merge_below: merging the branches with |x| < 1e+06 pu leaves 1 bus",
    ),
    (
        "no numbers of sources",
        _sub("n_sources: [1]", "n_sources: []"),
        "sources.n_sources: give at least one number of sources",
    ),
    (
        "no source sets",
        _sub("{n_sources: [1], placements: 1}", "{nodes: []}"),
        "sources.nodes: give at least one source set",
    ),
    (
        "duplicate source sets",
        _sub("{n_sources: [1], placements: 1}", "{nodes: [[1, 5], [3], [5, 1]]}"),
        "sources.nodes: source sets 0 and 2 (from 0) are the same buses [1, 5]",
    ),
    ("seed true", _sub("seed: 7", "seed: true"), "seed: Input should be a valid integer"),
    ("seed a float", _sub("seed: 7", "seed: 7.0"), "seed: Input should be a valid integer"),
    (
        "realisations true",
        _sub("realisations: 4", "realisations: true"),
        "simulation.realisations: Input should be a valid integer",
    ),
    (
        "duplicate top-level key",
        GOOD + "seed: 8\n",
        "line 9: seed: key given twice (first on line 2)",
    ),
    (
        "duplicate nested key",
        _sub("sigma: 0.05,", "sigma: 0.05, sigma: 0.06,"),
        "line 6: sigma: key given twice (first on line 6)",
    ),
    (
        "duplicate key in a block mapping",
        GOOD + "theory:\n  green_functions: true\n  green_functions: false\n",
        "line 11: green_functions: key given twice (first on line 10)",
    ),
    (
        "isolated bus in a case file",
        _grid(ISOLATED),
        "the in-service branches form 2 islands; the main one has 5 buses, not connected to it: 60",
    ),
    (
        "two islands in a case file",
        _grid(ISLANDS),
        "the in-service branches form 2 islands; the main one has 3 buses, not connected to it: 40, 50",
    ),
    ("empty mpc.gen", _grid(NO_GEN), "nogen.m': mpc.gen is empty"),
    (
        "NaN reactance",
        _grid(NAN_X),
        "grid 'nanx': 1 in-service branches have a non-finite reactance",
    ),
    ("grid file a directory", _grid(_folder), "somedir' is a directory, not a MATPOWER .m file"),
    ("grid file a .m directory", _grid(_folder_m), "dir.m' is a directory, not a MATPOWER .m file"),
    (
        "inertia CSV missing column",
        _inertia_csv("bus,m\n1,2\n"),
        "inertia.0: {tmp}/inputs/machines.csv: missing column 'd' (expected bus, m, d)",
    ),
    (
        "inertia CSV bad value",
        _inertia_csv("bus,m,d\n1,2,zero\n"),
        "inertia.0: {tmp}/inputs/machines.csv: line 2",
    ),
    (
        "inertia CSV unknown bus",
        _inertia_csv("bus,m,d\n999,2,1\n"),
        "line 2: bus 999 is not a bus of the grid",
    ),
    (
        "inertia CSV missing buses",
        _inertia_csv("bus,m,d\n1,2,1\n"),
        "machines.csv: 117 buses missing: 2, 3,",
    ),
    (
        "inertia CSV absent",
        lambda tmp: _sub(
            "{profile: homogeneous, m: 1.0, d: 0.5}",
            "{profile: file, path: " + str(tmp / "none.csv") + "}",
        ),
        "inertia.0: {tmp}/none.csv: cannot read the file",
    ),
]


CONFIGS += [
    (
        "burn-in infinite",
        _sub("burn_in: 5.0", "burn_in: .inf"),
        "simulation.burn_in: Input should be a finite number",
    ),
    (
        "job memory overflowing",
        GOOD + "limits: {job_memory: '1e400 GB'}\n",
        "limits.job_memory: give a size with its unit",
    ),
    (
        "cluster cores a word",
        GOOD + "cluster: {kind: slurm, cores: two, memory: 1GB}\n",
        "cluster.cores must be a positive integer, got 'two'",
    ),
    (
        "cluster memory a number",
        GOOD + "cluster: {kind: slurm, cores: 2, memory: 3}\n",
        "cluster.memory must be a size with its unit",
    ),
    (
        "flow lists nested 10,000 deep",
        GOOD + "theory: " + "[" * 10_000 + "]" * 10_000 + "\n",
        "line 9: nested more than 32 deep",
    ),
    (
        "block mappings nested 40 deep",
        GOOD
        + "theory:\n"
        + "".join(" " * (k + 1) + f"k{k}:\n" for k in range(40))
        + " " * 41
        + "1\n",
        "line 40: nested more than 32 deep",
    ),
    (
        "a 100,000-digit seed",
        _sub("seed: 7", "seed: " + "9" * 100_000),
        "line 2: an integer of 100000 digits (at most 100)",
    ),
    (
        "a seed past 128 bits",
        _sub("seed: 7", f"seed: {2**128}"),
        "seed: Input should be less than or equal to 340282366920938463463374607431768211455",
    ),
    (
        "aliases copied out to 10^7 values",
        GOOD + "cluster:\n  a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + _ALIASES,
        "line 16: aliases copy out to 11,111,111 values (at most 2,000,000)",
    ),
    (
        "an alias inside itself",
        GOOD + "cluster: &c {kind: slurm, again: *c}\n",
        "line 9: an alias refers to a mapping or list that contains it",
    ),
    (
        "inertia true",
        _sub("m: 1.0", "m: true"),
        "inertia.0.m: Input should be a number, not the boolean true",
    ),
    (
        "sigma true",
        _sub("sigma: 0.05", "sigma: true"),
        "noise.sigma: Input should be a number, not the boolean true",
    ),
    (
        "kurtosis false",
        _sub("kurtosis: 2.0", "kurtosis: false"),
        "noise.kurtosis: Input should be a number, not the boolean false",
    ),
    (
        "tau0 true in a list",
        _sub("tau0: [0.5]", "tau0: [0.5, true]"),
        "noise.tau0.1: Input should be a number, not the boolean true",
    ),
    (
        "duplicate key in a list's mapping",
        _sub("m: 1.0, d: 0.5", "m: 1.0, d: 0.5, m: 2.0"),
        "line 5: m: key given twice (first on line 5)",
    ),
    (
        "correlated components out of reach",
        _sub(
            "skewness: -0.5, kurtosis: 2.0",
            "skewness: -1.0, kurtosis: 1.13",
            _sub("placements: 1}", "placements: 1, correlation: 0.99}"),
        ),
        "sources.correlation: correlation 0.99 with skewness -1.0, kurtosis 1.13 needs "
        "components with ã3 = -1.014, ã4 = 1.153, which no Lévy-driven OU process reaches",
    ),
    ("baseMVA 0", _grid(BASE_0), "base0.m': mpc.baseMVA = 0; the base power must be a positive"),
    ("baseMVA NaN", _grid(BASE_NAN), "basenan.m': mpc.baseMVA = nan; the base power must be"),
    ("baseMVA negative", _grid(BASE_NEG), "baseneg.m': mpc.baseMVA = -100; the base power must"),
    (
        "bus number not an integer",
        _grid(HALF_BUS),
        "halfbus.m': BUS_I = 20.5 in mpc.bus is not a bus number (a positive integer)",
    ),
    (
        "no reference bus",
        _grid(NO_SLACK),
        "noslack.m': no in-service generator at a reference bus (BUS_TYPE 3 in mpc.bus)",
    ),
    (
        "every generator out of service",
        _grid(GENS_OUT),
        "gensout.m': no generator is in service (GEN_STATUS > 0 in mpc.gen)",
    ),
    (
        "inertia CSV m past any machine",
        _inertia_csv("bus,m,d\n1,1e300,1\n"),
        "machines.csv: line 2: m = 1e+300 pu s^2 at bus 1 exceeds 1e+12 pu s^2",
    ),
    (
        "inertia CSV d past any machine",
        _inertia_csv("bus,m,d\n1,1,1e300\n"),
        "machines.csv: line 2: d = 1e+300 pu s at bus 1 exceeds 1e+12 pu s",
    ),
]


@pytest.fixture
def inputs(tmp_path) -> Path:
    (tmp_path / "inputs").mkdir()
    return tmp_path


@pytest.mark.parametrize("text, message", [c[1:] for c in CONFIGS], ids=[c[0] for c in CONFIGS])
def test_a_config_mistake_is_one_line_exit_2_and_writes_nothing(inputs, capsys, text, message):
    cfg = inputs / "inputs" / "c.yaml"
    cfg.write_text(text(inputs) if callable(text) else text)
    before = files_under(inputs)
    rc = main(["run", str(cfg), "-o", str(inputs / "out.zarr"), "--workers", "1", "--no-progress"])
    line = one_error_line(capsys)
    assert rc == 2
    assert message.format(tmp=inputs) in line
    assert files_under(inputs) == before


def _readonly_folder(tmp: Path) -> Path:
    folder = tmp / "inputs" / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:  # root writes anywhere: take a folder no one may write in
        (folder / "probe").touch()
    except OSError:
        return folder
    (folder / "probe").unlink()
    return Path("/proc")


def _corrupt_store(tmp: Path) -> Path:
    store = tmp / "inputs" / "bad.zarr"
    store.mkdir()
    (store / "zarr.json").write_text('{"zarr_format": 3, "node_type": "gro')
    return store


def _foreign_store(tmp: Path) -> Path:
    store = tmp / "inputs" / "other.zarr"
    store.mkdir()
    (store / "zarr.json").write_text(
        json.dumps({"zarr_format": 3, "node_type": "group", "attributes": {}})
    )
    return store


def _a_file(tmp: Path) -> Path:
    (tmp / "inputs" / "notes.txt").write_text("not a store\n")
    return tmp / "inputs" / "notes.txt"


def _non_utf8(tmp: Path) -> Path:
    path = tmp / "inputs" / "latin1.yaml"
    path.write_bytes(_sub("name: clitest", "name: clit\xe9st").encode("latin-1"))
    return path


def _good(tmp: Path) -> Path:
    path = tmp / "inputs" / "good.yaml"
    path.write_text(GOOD)
    return path


def _bad_csv_label(tmp: Path) -> str:
    path = tmp / "inputs" / "machines.csv"
    path.write_text("bus,m\n1,2\n")
    return f"file(path={path})"


def _binary(tmp: Path) -> Path:
    path = tmp / "inputs" / "binary.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    return path


def _huge(tmp: Path) -> Path:
    path = tmp / "inputs" / "huge.yaml"
    path.write_text(GOOD + "# padding\n" * 500_000)  # 5 MB
    return path


def _long_name(tmp: Path) -> Path:
    path = tmp / "inputs" / "long.yaml"
    path.write_text(_sub("name: clitest", "name: " + "n" * 300))
    return path


def _dangling(tmp: Path) -> Path:
    link = tmp / "inputs" / "link.zarr"
    link.symlink_to(tmp / "inputs" / "gone" / "x.zarr")
    return link


def _lock_folder(tmp: Path) -> Path:
    (tmp / "inputs" / "held.zarr.lock").mkdir()
    return tmp / "inputs" / "held.zarr"


def _run(*extra, output=None):
    def argv(tmp: Path) -> list[str]:
        out = output(tmp) if output else tmp / "out.zarr"
        return ["run", str(_good(tmp)), "-o", str(out), "--no-progress", *extra]

    return argv


COMMANDS = [
    (
        "non-UTF-8 config",
        lambda tmp: ["run", str(_non_utf8(tmp)), "-o", str(tmp / "out.zarr")],
        "latin1.yaml: line 1 not UTF-8 text (byte 0xe9)",
    ),
    (
        "-o a file",
        _run("--workers", "1", output=_a_file),
        "notes.txt: a file is there, not a store folder",
    ),
    (
        "-o missing parent",
        _run("--workers", "1", output=lambda tmp: tmp / "no" / "such" / "x.zarr"),
        "/no/such does not exist",
    ),
    (
        "-o in a read-only folder",
        _run("--workers", "1", output=lambda tmp: _readonly_folder(tmp) / "x.zarr"),
        ": cannot write in ",
    ),
    (
        "--scheduler unreachable",
        _run("--scheduler", "tcp://127.0.0.1:1"),
        "--scheduler: cannot reach tcp://127.0.0.1:1",
    ),
    (
        "--scheduler malformed",
        _run("--scheduler", "nonsense::://"),
        "--scheduler: 'nonsense::://' is not a scheduler address",
    ),
    (
        "--scheduler without port",
        _run("--scheduler", "tcp://localhost"),
        "--scheduler: 'tcp://localhost' is not a scheduler address",
    ),
    (
        "show a folder",
        lambda tmp: ["show", str(_folder(tmp))],
        "somedir: not a sweep store (no zarr.json)",
    ),
    (
        "show a file",
        lambda tmp: ["show", str(_a_file(tmp))],
        "notes.txt: a file, not a sweep store",
    ),
    (
        "show a corrupt zarr.json",
        lambda tmp: ["show", str(_corrupt_store(tmp))],
        "bad.zarr: zarr.json is corrupt",
    ),
    (
        "show a foreign Zarr store",
        lambda tmp: ["show", str(_foreign_store(tmp))],
        "other.zarr: not a sweep store (a Zarr store not written by gridnoise run)",
    ),
    (
        "report a folder",
        lambda tmp: ["report", str(_folder(tmp)), "-o", str(tmp / "rep")],
        "somedir: not a sweep store (no zarr.json)",
    ),
    (
        "report a corrupt zarr.json",
        lambda tmp: ["report", str(_corrupt_store(tmp)), "-o", str(tmp / "rep")],
        "bad.zarr: zarr.json is corrupt",
    ),
    (
        "grid --inertia unknown",
        lambda tmp: ["grid", "case118", "--inertia", "bogus"],
        "--inertia: 'bogus': profile: Input should be 'homogeneous'",
    ),
    (
        "grid --inertia file without path",
        lambda tmp: ["grid", "case118", "--inertia", "file"],
        "--inertia: 'file': profile 'file' needs 'path'",
    ),
    (
        "grid --inertia bad CSV",
        lambda tmp: ["grid", "case118", "--inertia", _bad_csv_label(tmp)],
        "machines.csv: missing column 'd'",
    ),
    (
        "grid --inertia wrong parameter",
        lambda tmp: ["grid", "case118", "--inertia", "homogeneous(H=4)"],
        "profile 'homogeneous' takes ['d', 'm'], not ['H']",
    ),
    (
        "grid --inertia not key=value",
        lambda tmp: ["grid", "case118", "--inertia", "homogeneous(m)"],
        "parameter 'm' is not key=value",
    ),
    ("grid isolated bus", lambda tmp: ["grid", str(ISOLATED(tmp))], "form 2 islands"),
    (
        "grid two islands",
        lambda tmp: ["grid", str(ISLANDS(tmp))],
        "the main one has 3 buses, not connected to it: 40, 50",
    ),
    ("grid empty mpc.gen", lambda tmp: ["grid", str(NO_GEN(tmp))], "mpc.gen is empty"),
    (
        "grid a directory",
        lambda tmp: ["grid", str(_folder_m(tmp))],
        "is a directory, not a MATPOWER .m file",
    ),
    ("grid NaN reactance", lambda tmp: ["grid", str(NAN_X(tmp))], "non-finite reactance"),
    (
        "non-UTF-8 config with an override",
        lambda tmp: ["run", str(_non_utf8(tmp)), "seed=3", "-o", str(tmp / "out.zarr")],
        "latin1.yaml: line 1 not UTF-8 text (byte 0xe9)",
    ),
    (
        "binary config with an override",
        lambda tmp: ["run", str(_binary(tmp)), "seed=3", "-o", str(tmp / "out.zarr")],
        "binary.yaml: line 2 not UTF-8 text (byte 0x80)",
    ),
    (
        "config larger than 4 MiB",
        lambda tmp: ["run", str(_huge(tmp)), "-o", str(tmp / "out.zarr")],
        "huge.yaml: larger than 4 MiB, not a config",
    ),
    (
        "config an endless device",
        lambda tmp: ["config", "/dev/zero"],
        "/dev/zero: larger than 4 MiB",
    ),
    (
        "override nested 10,000 deep",
        _run("--workers", "1", "theory.x=" + "[" * 10_000 + "]" * 10_000),
        "override theory.x: line 1: nested more than 32 deep",
    ),
    (
        "override a 100,000-digit seed",
        _run("--workers", "1", "seed=" + "9" * 100_000),
        "override seed: line 1: an integer of 100000 digits (at most 100)",
    ),
    (
        "override seed true",
        _run("--workers", "1", "noise.sigma=true"),
        "noise.sigma: Input should be a number, not the boolean true",
    ),
    (
        "duplicate key in an override's value",
        _run("--workers", "1", "theory={green_functions: true, green_functions: false}"),
        "override theory: line 1: green_functions: key given twice (first on line 1)",
    ),
    (
        "-o given twice",
        _run("--workers", "1", "-o", "second.zarr"),
        "-o/--output given twice (see gridnoise run --help)",
    ),
    (
        "--workers given twice",
        _run("--workers", "1", "--workers", "2"),
        "--workers given twice",
    ),
    (
        "an abbreviated option",
        _run("--worker", "1"),
        "unrecognized arguments: --worker 1 (see gridnoise run --help)",
    ),
    (
        "an abbreviated option of report",
        lambda tmp: ["report", str(tmp / "x.zarr"), "--form", "pdf"],
        "unrecognized arguments: --form pdf",
    ),
    (
        "an abbreviated option of the main parser",
        lambda tmp: ["--verb", "grids"],
        "unrecognized arguments: --verb",
    ),
    (
        "-o longer than the file system allows",
        _run("--workers", "1", output=lambda tmp: tmp / ("x" * 300 + ".zarr")),
        "is longer than the file system allows",
    ),
    (
        "name longer than the file system allows",
        lambda tmp: ["run", str(_long_name(tmp)), "--workers", "1"],
        "gridnoise: error: name nnnnnnnn",
    ),
    (
        "-o a dangling symbolic link",
        _run("--workers", "1", output=_dangling),
        "link.zarr: a symbolic link to ",
    ),
    (
        "-o whose lock file is a folder",
        _run("--workers", "1", output=_lock_folder),
        "held.zarr.lock, where the store's lock file goes, is a folder; remove it",
    ),
]


@pytest.mark.parametrize("argv, message", [c[1:] for c in COMMANDS], ids=[c[0] for c in COMMANDS])
def test_a_command_line_mistake_is_one_line_exit_2_and_writes_nothing(
    inputs, capsys, monkeypatch, argv, message
):
    import sweep._driver

    def connect(**kwargs):  # an unreachable scheduler fails fast, before dask's 30 s wait
        raise AssertionError(f"the sweep tried to connect: {kwargs}")

    monkeypatch.setattr(sweep._driver, "connect", connect)
    monkeypatch.chdir(inputs)  # a store named from the config would be made here
    args = argv(inputs)
    before = files_under(inputs)
    try:
        rc = main(args)
    except SystemExit as exc:  # argparse's mistakes: exit code 2, as the console script's
        rc = exc.code
    line = one_error_line(capsys)
    assert rc == 2
    assert message in line
    assert files_under(inputs) == before


def test_grid_takes_m_and_d_in_the_label_spelling(capsys):
    assert main(["grid", "case118", "--inertia", "homogeneous(m=2,d=1)"]) == 0
    out = capsys.readouterr().out
    assert "inertia     homogeneous(m=2.0,d=1.0): m in [2, 2] pu s^2, d in [1, 1] pu s" in out
    assert "damping time m/d: 2 .. 2 s" in out


def test_a_locked_store_is_one_line_naming_the_holder(inputs, capsys):
    store = inputs / "held.zarr"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(f"""\
            import sys, time
            from pathlib import Path
            from sweep._lock import StoreLock
            with StoreLock(Path({str(store)!r})):
                print("held", flush=True)
                time.sleep(60)
            """),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        cfg = _good(inputs)
        rc = main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"])
        line = one_error_line(capsys)
        assert rc == 2
        assert f"pid {holder.pid}" in line
        assert not store.exists()
    finally:
        holder.kill()
        holder.communicate()


SIGMA_FAILS = _sub("sigma: 0.05", "sigma: 50.0")  # every realisation desynchronises


def test_report_on_a_store_without_a_finished_job_is_one_line(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(SIGMA_FAILS)
    store = tmp_path / "failed.zarr"
    rc = main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"])
    assert rc == 1, capsys.readouterr()
    assert "1 failed" in capsys.readouterr().out
    rc = main(["report", str(store), "-o", str(tmp_path / "rep")])
    line = one_error_line(capsys)
    assert rc == 2
    assert "failed.zarr: no job has finished (1 failed, 0 not run): nothing to report" in line
    assert not (tmp_path / "rep").exists()  # nothing half-written: no empty figures or tables
    assert not (tmp_path / "rep").exists()
    # the same store from another config: a short line naming the keys, and the CLI's flag
    cfg.write_text(SIGMA_FAILS.replace("seed: 7", "seed: 8"))
    rc = main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"])
    line = one_error_line(capsys)
    assert rc == 2
    assert (
        "failed.zarr holds a sweep of another config (seed: 7 -> 8); rerun with --overwrite" in line
    )
    # short: under 200 characters with the 61 of the serial run's tmp folder that this
    # bound was set with, i.e. < 139 without the folder (pytest-xdist's folders are longer)
    assert len(line.replace(str(tmp_path), "")) < 139


def test_the_console_script_gives_one_line_for_an_unreachable_scheduler(inputs):
    tmp_path = inputs
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cfg = _good(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[1]))
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "gridnoise",
            "run",
            str(cfg),
            "-o",
            str(tmp_path / "s.zarr"),
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert p.returncode == 2, p.stderr
    assert (
        p.stderr.startswith("gridnoise: error: --scheduler: cannot reach")
        and "Traceback" not in p.stderr
    )
    assert len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s.zarr").exists()
