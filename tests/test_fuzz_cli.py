"""Fuzzing the command line with generated configs, valid and broken (issue #17).

Every outcome of ``gridnoise run`` is one of three: exit 0 with every job done, exit 1
with the failed jobs recorded in the store, or exit 2 with one line ``gridnoise: error:``
and no store. Never a traceback, never a hang, never a partial store from a refused
config. The configs are drawn by hypothesis around a small valid sweep on the five-bus
case file tests/data/case5_traps.m (shipped case118 in the slow variant): each key
either valid or broken in one of the ways users break it. A second generator takes a
valid config to the edges of what the reader takes: nesting (in the file and in
overrides), huge numbers, booleans where numbers go, odd encodings, alias bombs, keys
given twice at every depth. The runs join one real dask
scheduler with one worker process started for the module (``--scheduler``), and a few
go through the console script in a subprocess.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from gridnoise.cli import main

DATA = Path(__file__).parent / "data"
CASE5 = DATA / "case5_traps.m"
BUSES = [10, 20, 30, 40, 50]
CASE_SECONDS = 60  # a case running longer than this is a hang
MACHINES = "bus,m,d\n" + "".join(f"{b},{1 + k / 4},{0.5 + k / 10}\n" for k, b in enumerate(BUSES))


class Hang(Exception):
    """A case ran past CASE_SECONDS."""


@pytest.fixture(scope="module")
def scheduler():
    """A real dask scheduler with one single-threaded worker process, shared by the cases."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster),
    ):
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """Files the configs name: a machine-data CSV, a broken one, a folder."""
    root = tmp_path_factory.mktemp("fuzz-inputs")
    (root / "machines.csv").write_text(MACHINES)
    (root / "broken.csv").write_text("bus,m\n10,1\n")
    (root / "folder").mkdir()
    return root


# --- the config generator ---------------------------------------------------------------


def either(valid, broken, p_broken=0.1):
    """A key's value: valid, or (with probability about p_broken) broken.

    hypothesis leans to small integers, so the small ones pick the valid branch.
    """
    return st.integers(0, 99).flatmap(lambda u: broken if u >= 100 * (1 - p_broken) else valid)


NUM_BROKEN = st.sampled_from(
    [0, -1.0, float("inf"), float("nan"), 1e300, -1e-300, "x", None, True, [1.0]]
)


def grid_section(inputs: Path, big: bool):
    valid = [
        {"file": str(CASE5)},
        {"file": str(CASE5), "kron": "none"},
        {"file": str(CASE5), "merge_below": 0.05},
    ]
    if big:
        valid.append({"case": "case118"})
    broken = [
        {"case": "case999"},
        {"file": str(inputs / "missing.m")},
        {"file": str(inputs / "folder")},
        {"file": str(inputs / "machines.csv")},
        {"case": "case118", "file": str(CASE5)},
        {"file": str(CASE5), "kron": "bogus"},
        {"file": str(CASE5), "merge_below": 1e6},
        {"file": str(CASE5), "merge_below": -1},
        {},
        "case118",
    ]
    return either(st.sampled_from(valid), st.sampled_from(broken))


def inertia_entry(inputs: Path):
    valid = st.one_of(
        st.builds(
            lambda m, d: {"profile": "homogeneous", "m": m, "d": d},
            st.sampled_from([0.0, 0.5, 1.0, 4.0]),
            st.sampled_from([0.1, 0.5, 2.0]),
        ),
        st.just({"profile": "kuramoto"}),
        st.just({"profile": "realistic"}),
        st.builds(
            lambda f: {"profile": "low_inertia", "fraction": f, "seed": 3},
            st.sampled_from([0.0, 0.5, 1.0]),
        ),
        st.just({"profile": "file", "path": str(inputs / "machines.csv")}),
    )
    broken = st.one_of(
        st.builds(lambda v: {"profile": "homogeneous", "m": v, "d": 0.5}, NUM_BROKEN),
        st.builds(lambda v: {"profile": "homogeneous", "m": 1.0, "d": v}, NUM_BROKEN),
        st.sampled_from(
            [
                {"profile": "heavy"},
                {"profile": "homogeneous", "H": 4},
                {"profile": "low_inertia"},
                {"profile": "file"},
                {"profile": "file", "path": str(inputs / "broken.csv")},
                {"profile": "file", "path": str(inputs / "none.csv")},
                {"profile": "low_inertia", "fraction": 0.5, "seed": True},
                {"profile": "homogeneous", "m": 1e-9, "d": 1e9},
            ]
        ),
    )
    return either(valid, broken)


def inertia_section(inputs: Path):
    entries = st.lists(inertia_entry(inputs), min_size=1, max_size=2, unique_by=str)
    return either(
        entries, st.sampled_from([[], None, "homogeneous", [{"profile": "kuramoto"}] * 2])
    )


def tau0_list():
    valid = st.lists(
        st.sampled_from([0.01, 0.1, 0.5, 5.0, 1000.0]), min_size=1, max_size=2, unique=True
    )
    broken = st.sampled_from(
        [[], [0.5, 0.5], [-1.0], [1e-300], [1e300], [1e-5], ["a"], 0.0, [float("nan")]]
    )
    return either(valid, broken)


def noise_section():
    levy = st.fixed_dictionaries(
        {
            "model": st.just("levy"),
            "sigma": either(st.sampled_from([0.02, 50.0, 0.001, 0.1]), NUM_BROKEN),  # 50: jobs fail
            "skewness": either(st.sampled_from([0.0, -0.5, 0.3]), st.sampled_from([5.0, "x"])),
            "kurtosis": either(st.sampled_from([0.0, 1.0, 2.0]), st.sampled_from([-1.0, 0.01])),
            "tau0": tau0_list(),
        }
    )
    lognormal = st.fixed_dictionaries(
        {
            "model": st.just("lognormal"),
            "sigma": either(st.sampled_from([0.01, 0.05]), NUM_BROKEN),
            "log_std": either(st.sampled_from([0.2, 0.5, 1.0]), st.sampled_from([0.0, 4.0])),
            "asymmetry": either(st.sampled_from([-0.5, 0.0, 0.7]), st.sampled_from([2.0])),
            "tau0": tau0_list(),
        }
    )
    return either(st.one_of(levy, lognormal), st.sampled_from([{"model": "cauchy"}, {}, None, 3]))


def sources_section():
    counts = st.lists(st.integers(1, 3), min_size=1, max_size=2, unique=True)
    random = st.fixed_dictionaries(
        {"n_sources": counts},
        optional={
            "placements": st.integers(1, 2),
            "nested": st.booleans(),
            "candidates": st.sampled_from(["all", "generators", "loads"]),
        },
    )
    sets = st.lists(
        st.lists(st.sampled_from(BUSES), min_size=1, max_size=2, unique=True),
        min_size=1,
        max_size=2,
    ).map(lambda s: {"nodes": s})
    broken = st.sampled_from(
        [
            {"n_sources": []},
            {"nodes": []},
            {"n_sources": [0]},
            {"n_sources": [99]},
            {"nodes": [[999]]},
            {"nodes": [[10], [10]]},
            {"nodes": [[10], [20, 30], [40, 50]]},
            {"n_sources": [1, 1]},
            {"n_sources": [1], "nodes": [[10]]},
            {"placements": 2},
            {"n_sources": [True]},
            {"nodes": [[10, 10]]},
        ]
    )
    return either(st.one_of(random, sets), broken)


def simulation_section():
    run = st.fixed_dictionaries(
        {
            "duration": st.sampled_from([2.0, 3.0]),
            "burn_in": st.sampled_from([0.0, 0.5, 1.0]),
            "realisations": st.integers(1, 2),
        },
        optional={
            "dt": st.sampled_from([0.005, 0.01, 0.02]),
            "dynamics": st.sampled_from(["nonlinear", "linear"]),
            "scheme": st.sampled_from(["auto", "rk4", "stiff"]),
            "observe": st.lists(st.sampled_from(BUSES), min_size=1, max_size=2, unique=True),
            "record_noise": st.sampled_from([0, 10]),
        },
    )
    broken = st.sampled_from(
        [
            {"dt": 0.03, "duration": 2.0},
            {"duration": 2.0, "burn_in": 2.0},
            {"dt": 30.0},
            {"dt": 1.0, "duration": 300.0, "burn_in": 60.0, "scheme": "stiff"},
            {"dt": 0.5, "duration": 2.0, "burn_in": 0.5, "scheme": "rk4"},
            {"duration": 2.0, "burn_in": 0.505, "dt": 0.01},
            {"scheme": "euler"},
            {"duration": 2.0, "realisations": 0},
            {"duration": 2.0, "observe": [999]},
            {"duration": 2.0, "histogram_bins": 1},
            {"duration": -1.0},
            "yes",
        ]
    )
    return either(st.one_of(run, st.just(False)), broken)


def disturbance_section():
    valid = st.fixed_dictionaries(
        {"bus": st.sampled_from(BUSES), "delta_p": st.sampled_from([20.0, -10.0])},
        optional={"window": st.just(0.1), "duration": st.just(0.3), "dt": st.just(0.005)},
    )
    broken = st.sampled_from(
        [
            {"bus": 999, "delta_p": 20.0},
            {"bus": 10, "delta_p": 0.0},
            {"bus": 10, "delta_p": 20.0, "window": 5.0},
            {"bus": 10, "delta_p": 20.0, "dt": 0.007, "duration": 0.3},
            {"bus": True, "delta_p": 20.0},
        ]
    )
    return either(valid, broken)


@st.composite
def configs(draw, inputs: Path, big: bool = False) -> bytes:
    """YAML bytes of one config: mostly valid keys, some broken, some broken text."""
    cfg = {
        "name": draw(either(st.just("fuzz"), st.sampled_from(["", "a b", 3]))),
        "seed": draw(either(st.integers(0, 2**32), st.sampled_from([True, -1, 1.5, "7", None]))),
        "grid": draw(grid_section(inputs, big)),
        "inertia": draw(inertia_section(inputs)),
    }
    if draw(st.integers(0, 9)) == 9:
        cfg["disturbance"] = draw(disturbance_section())
        if draw(st.booleans()):
            cfg["inertia"] = [{"profile": "homogeneous", "m": 1.0, "d": 0.5}]
    else:
        cfg["noise"] = draw(noise_section())
        cfg["sources"] = draw(sources_section())
        cfg["simulation"] = draw(simulation_section())
        if draw(st.integers(0, 4)) == 4:
            cfg["theory"] = {"green_functions": True}
    if draw(st.integers(0, 19)) == 19:
        cfg[draw(st.sampled_from(["colour", "Seed", "simulations"]))] = 1
    text = yaml.safe_dump(cfg, sort_keys=False)
    mutation = draw(st.integers(0, 39))  # the last four: broken text
    if mutation == 36:
        text += "seed: 8\n"  # a duplicate key
    elif mutation == 37:
        text = text[: draw(st.integers(0, len(text)))]  # a truncated file
    elif mutation == 38:
        return text.encode() + b"\xff\xfe"  # not UTF-8
    elif mutation == 39:
        text = text.replace(":", "", 1)
    return text.encode()


# --- running one case -------------------------------------------------------------------


def _alarm(signum, frame):
    raise Hang(f"a case ran past {CASE_SECONDS} s")


def run_case(config: bytes, scheduler: str, overrides: tuple[str, ...] = ()) -> None:
    """Run one config (and ``KEY=VALUE`` overrides) through the CLI and check that its
    outcome is one of the three."""
    with tempfile.TemporaryDirectory() as tmp:
        path, store = Path(tmp) / "c.yaml", Path(tmp) / "out.zarr"
        path.write_bytes(config)
        out, err = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(CASE_SECONDS)
        root, saved = logging.getLogger(), logging.getLogger().handlers[:]
        level = root.level
        handler = logging.StreamHandler(err)  # the console script's stderr, as it logs
        handler.setLevel(logging.WARNING)
        root.handlers = [handler]
        root.setLevel(logging.WARNING)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                rc = main(
                    ["run", str(path), *overrides, "-o", str(store), "--scheduler", scheduler]
                    + ["--no-progress"]
                )
        except Hang:
            pytest.fail(f"hang on\n{config.decode(errors='replace')}")
        except BaseException as exc:  # a traceback: the defect this test hunts
            raise AssertionError(
                f"{type(exc).__name__}: {exc}\non config:\n{config.decode(errors='replace')}"
            ) from exc
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
            root.handlers = saved
            root.setLevel(level)
        check_outcome(rc, err.getvalue(), store, config)
        if os.environ.get("GRIDNOISE_FUZZ_LOG"):
            with open(os.environ["GRIDNOISE_FUZZ_LOG"], "a") as log:
                log.write(f"{rc} {time.perf_counter() - t0:.2f} {err.getvalue().strip()[:150]}\n")


def check_outcome(rc: int, err: str, store: Path, config: bytes) -> None:
    where = f"\nexit {rc}, stderr:\n{err}\nconfig:\n{config.decode(errors='replace')}"
    assert rc in (0, 1, 2), where
    assert "Traceback" not in err, where
    if rc == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("gridnoise: error: "), where
        assert not store.exists(), "a refused config left a store behind" + where
        return
    with xr.open_zarr(store) as ds:
        done, failed = np.asarray(ds.done), np.asarray(ds.failed)
        errors = np.array([str(e) for e in np.asarray(ds.error).ravel()]).reshape(failed.shape)
    assert np.all(done ^ failed), "a job neither done nor failed" + where
    if rc == 0:
        assert done.all(), where
    else:
        assert failed.any(), "exit 1 without a failed job recorded" + where
        assert all(e.strip() for e in errors[failed]), "a failed job without its error" + where


_SMALL = f"""\
name: fuzz
seed: 1
grid: {{file: {CASE5}}}
inertia: [{{profile: homogeneous, m: 1.0, d: 0.5}}]
noise: {{model: levy, sigma: SIGMA, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}}
sources: {{n_sources: [1, 2]}}
"""
FAILING = (
    _SMALL.replace("SIGMA", "50.0")
    + "simulation: {dt: 0.01, duration: 3.0, burn_in: 1.0, realisations: 1}\n"
).encode()


# --- inputs at the edges: nesting, huge numbers, booleans, encodings, aliases ------------

#: A valid, quick (theory only) config, as a mapping; NUMBER marks where a number goes.
_EDGE_BASE = {
    "name": "edge",
    "seed": 1,
    "grid": {"file": str(CASE5)},
    "inertia": [{"profile": "homogeneous", "m": 1.0, "d": 0.5}],
    "noise": {"model": "levy", "sigma": 0.02, "skewness": -0.5, "kurtosis": 2.0, "tau0": [0.5]},
    "sources": {"n_sources": [1, 2]},
    "simulation": False,
}
#: Where a number is expected: (path into _EDGE_BASE, a valid value).
_NUMBERS = [
    (("seed",), "1"),
    (("inertia", 0, "m"), "1"),
    (("inertia", 0, "d"), "0.5"),
    (("noise", "sigma"), "1"),  # an int where a float goes: valid
    (("noise", "tau0", 0), "0.5"),
    (("noise", "kurtosis"), "2"),
    (("sources", "n_sources", 0), "1"),
]
_HUGE = [
    "9" * 20,
    "9" * 400,
    "-" + "9" * 400,
    "9" * 5000,
    "9" * 100_000,
    "1.0e400",
    "-1.0e400",
    "1e400",
    ".inf",
    "-.inf",
    ".nan",
    "1.7976931348623157e308",
    "5.0e-324",
    "0x7fffffffffffffffffff",
    "1" + "0" * 300 + ".5",
]
_BOOLEANS = ["true", "false", "True", "yes", "no", "on", "off", "y"]


def _set_raw(path: tuple, raw: str) -> bytes:
    """The base config's YAML with the value at ``path`` written as the token ``raw``."""
    data = yaml.safe_load(yaml.safe_dump(_EDGE_BASE))
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = "@RAW@"
    return yaml.safe_dump(data, sort_keys=False).replace("'@RAW@'", raw).encode()


def _nested(depth: int, block: bool) -> str:
    if not block:
        return "[" * depth + "1" + "]" * depth
    return (
        "\n" + "".join(" " * (k + 2) + f"k{k}:\n" for k in range(depth)) + " " * (depth + 2) + "1"
    )


def _aliases(levels: int, fan: int) -> str:
    lines = [f"  l0: &l0 [{', '.join(['1'] * fan)}]"]
    lines += [f"  l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * fan)}]" for k in range(1, levels)]
    return "cluster:\n" + "\n".join(lines) + "\n"


@st.composite
def edge_configs(draw) -> tuple[bytes, tuple[str, ...]]:
    """A config at an edge of what the reader takes, and overrides: ``(bytes, overrides)``."""
    base = yaml.safe_dump(_EDGE_BASE, sort_keys=False)
    kind = draw(
        st.sampled_from(["deep", "deep override", "huge", "huge override", "boolean"])
        | st.sampled_from(["boolean override", "encoding", "aliases", "duplicate"])
    )
    if kind == "deep":
        depth, block = draw(st.sampled_from([3, 31, 33, 200, 10_000])), draw(st.booleans())
        key = draw(st.sampled_from(["theory", "colour", "cluster"]))
        return (
            base + f"{key}: " + _nested(min(depth, 200) if block else depth, block) + "\n"
        ).encode(), ()
    if kind == "deep override":
        depth = draw(st.sampled_from([31, 33, 10_000]))
        return base.encode(), ("theory.x=" + _nested(depth, block=False),)
    path, _ = draw(st.sampled_from(_NUMBERS))
    if kind in ("huge", "boolean"):
        return _set_raw(path, draw(st.sampled_from(_HUGE if kind == "huge" else _BOOLEANS))), ()
    if kind in ("huge override", "boolean override"):
        raw = draw(st.sampled_from(_HUGE if kind == "huge override" else _BOOLEANS))
        return base.encode(), (".".join(map(str, path)) + "=" + raw,)
    if kind == "aliases":
        if draw(st.booleans()):
            return (base + "cluster: &c {kind: slurm, again: *c}\n").encode(), ()
        levels, fan = draw(st.sampled_from([(2, 3), (5, 10), (7, 10), (40, 1)]))
        return (base + _aliases(levels, fan)).encode(), ()
    if kind == "duplicate":  # a key given twice, at every depth and in every style
        flow = yaml.safe_dump(_EDGE_BASE, sort_keys=False, default_flow_style=True)
        texts = [
            base + "seed: 2\n",
            base.replace("  sigma: 0.02\n", "  sigma: 0.02\n  sigma: 0.03\n"),
            base.replace("  m: 1.0\n", "  m: 1.0\n  m: 2.0\n"),
            flow.replace("sigma: 0.02", "sigma: 0.02, sigma: 0.03"),
            flow.replace("m: 1.0", "m: 1.0, m: 1.0"),
        ]
        if draw(st.booleans()):
            return base.encode(), ("noise={model: levy, model: levy, sigma: 0.02, tau0: 1}",)
        return draw(st.sampled_from(texts)).encode(), ()
    encoding = draw(
        st.sampled_from(["utf-8-sig", "utf-16", "utf-32", "latin-1", "nul", "crlf", "cr", "cut"])
    )
    overrides = draw(st.sampled_from([(), ("seed=2",)]))
    if encoding in ("utf-8-sig", "utf-16", "utf-32"):
        return base.encode(encoding), overrides
    if encoding == "latin-1":
        return ("# gr\u00fc\u00dfe\n" + base).encode("latin-1"), overrides
    if encoding == "nul":
        return base.encode().replace(b"\n", b"\n\x00", 1), overrides
    if encoding in ("crlf", "cr"):
        return base.replace("\n", "\r\n" if encoding == "crlf" else "\r").encode(), overrides
    return base.encode() + "# \u20ac".encode()[:-1], overrides  # a character cut in half


# --- the tests --------------------------------------------------------------------------

FAST = settings(
    derandomize=True,
    max_examples=30,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def test_every_generated_config_is_run_or_refused_in_one_line(scheduler, inputs):
    """Default suite: 30 fixed-seed cases on the five-bus case (about a minute at most)."""

    @FAST
    @given(config=configs(inputs))
    @example(config=FAILING)  # exit 1: every realisation desynchronises
    def case(config):
        run_case(config, scheduler)

    case()


def test_configs_at_the_edges_of_the_reader_are_run_or_refused_in_one_line(scheduler):
    """Default suite: 40 fixed-seed cases of deep nesting (in the file and in overrides),
    huge numbers, booleans where numbers go, odd encodings, alias bombs, repeated keys."""

    @settings(FAST, max_examples=40)
    @given(case=edge_configs())
    @example(case=(_set_raw(("noise", "sigma"), "9" * 100_000), ()))
    @example(case=(_set_raw(("inertia", 0, "m"), "true"), ()))
    @example(case=(yaml.safe_dump(_EDGE_BASE).encode("utf-16"), ("seed=2",)))
    def case(case):
        run_case(case[0], scheduler, case[1])

    case()


@pytest.mark.slow
def test_many_generated_configs_on_case118_are_run_or_refused_in_one_line(scheduler, inputs):
    @settings(FAST, max_examples=400, derandomize=False)
    @given(config=configs(inputs, big=True))
    def case(config):
        run_case(config, scheduler)

    case()


SUBPROCESS_CASES = [
    ("refused", "name: fuzz\nseed: true\n", 2),
    ("theory only", _SMALL.replace("SIGMA", "0.02") + "simulation: false\n", 0),
    ("every job failing", FAILING.decode(), 1),
]


@pytest.mark.parametrize(
    "text, expected",
    [
        pytest.param(*c[1:], id=c[0], marks=[pytest.mark.slow] if c[2] == 0 else [])
        for c in SUBPROCESS_CASES
    ],
)  # exit 0 through the CLI: tests/test_cli.py
def test_the_console_script_gives_the_same_three_outcomes(tmp_path, text, expected):
    cfg, store = tmp_path / "c.yaml", tmp_path / "out.zarr"
    cfg.write_text(text)
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[1]))
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "gridnoise",
            "run",
            str(cfg),
            "-o",
            str(store),
            "--workers",
            "1",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert p.returncode == expected, p.stderr
    check_outcome(p.returncode, p.stderr, store, text.encode())
