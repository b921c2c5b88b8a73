"""Helpers to test sweeps: dataset assertions, and small example jobs.

The assertions help users test their own job functions and stores. The example
jobs are deterministic functions of ``(params, seed)`` doing a little numpy
work; they live in this importable module so that worker processes can load
them, and the engine's own tests and benchmark use them.
"""

from __future__ import annotations

import os
import re
import time
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ._driver import SweepResult, run_sweep
from ._errors import JobFailed, TemplateError
from ._layout import extract_result, make_schema
from ._space import Axis, ParameterSpace, RandomAxis
from ._summary import open_store

__all__ = [
    "EXAMPLE_DEPENDS_ON",
    "N_ITEMS",
    "assert_job_result_matches_template",
    "assert_stores_equal",
    "busy_job",
    "example_job",
    "example_space",
    "example_template",
    "example_weight",
    "run_example",
    "trivial_job",
    "trivial_template",
]

#: Attributes that legitimately differ between two runs of one sweep.
VOLATILE_ATTRS = frozenset({"sweep_created", "sweep_versions"})


def _first_difference(a: np.ndarray, b: np.ndarray) -> tuple[int, ...] | None:
    if a.dtype.kind in "fc":
        same = (a == b) | (np.isnan(a) & np.isnan(b))
    else:
        same = a == b
    bad = np.argwhere(~np.asarray(same))
    return tuple(int(i) for i in bad[0]) if len(bad) else None


def _assert_same_variable(name: str, x: xr.Variable, y: xr.Variable) -> None:
    if x.dims != y.dims or x.shape != y.shape:
        raise AssertionError(f"{name}: dims/shape {x.dims}{x.shape} != {y.dims}{y.shape}")
    if x.dtype != y.dtype:
        raise AssertionError(f"{name}: dtype {x.dtype} != {y.dtype}")
    a, b = np.asarray(x.values), np.asarray(y.values)
    if a.dtype.kind in "biufc":
        equal = a.tobytes() == b.tobytes()
    else:
        equal = bool(np.array_equal(a, b))
    if not equal:
        where = _first_difference(a, b)
        detail = f" first at {where}: {a[where]!r} != {b[where]!r}" if where else " (bit patterns)"
        raise AssertionError(f"{name}: values differ{detail}")
    if x.attrs != y.attrs:
        raise AssertionError(f"{name}: attrs {x.attrs} != {y.attrs}")


def assert_stores_equal(
    a: str | os.PathLike[str] | xr.Dataset,
    b: str | os.PathLike[str] | xr.Dataset,
    *,
    check_attrs: bool = True,
) -> None:
    """Assert two sweep stores (or datasets) hold the same bits.

    Every variable and coordinate must have equal dims, dtype, attributes and
    bitwise-equal values (NaN equals NaN of the same bit pattern). With
    ``check_attrs``, dataset attributes must be equal too, except those that
    record when and with what versions a store was created.

    Raises
    ------
    AssertionError
        Naming the first difference.
    """
    ds_a = a if isinstance(a, xr.Dataset) else open_store(a)
    ds_b = b if isinstance(b, xr.Dataset) else open_store(b)
    names_a, names_b = set(map(str, ds_a.variables)), set(map(str, ds_b.variables))
    if names_a != names_b:
        raise AssertionError(
            f"variables differ: only in a {sorted(names_a - names_b)}, "
            f"only in b {sorted(names_b - names_a)}"
        )
    if set(ds_a.coords) != set(ds_b.coords):
        raise AssertionError(
            f"coordinates differ: {sorted(map(str, ds_a.coords))} != "
            f"{sorted(map(str, ds_b.coords))}"
        )
    for name in sorted(names_a):
        _assert_same_variable(name, ds_a.variables[name], ds_b.variables[name])
    if check_attrs:
        attrs_a = {k: v for k, v in ds_a.attrs.items() if k not in VOLATILE_ATTRS}
        attrs_b = {k: v for k, v in ds_b.attrs.items() if k not in VOLATILE_ATTRS}
        if attrs_a != attrs_b:
            keys = sorted(
                k for k in attrs_a.keys() | attrs_b.keys() if attrs_a.get(k) != attrs_b.get(k)
            )
            raise AssertionError(f"dataset attrs differ: {keys}")


def assert_job_result_matches_template(
    result: xr.Dataset | Mapping[str, Any],
    template: xr.Dataset,
    depends_on: Mapping[str, Sequence[str]] | None = None,
) -> None:
    """Assert a job's result fits a template (variables, dims, shapes, dtypes, coords).

    Raises
    ------
    AssertionError
        With the message the sweep would record for the job.
    """
    dims = sorted({d for ds in (depends_on or {}).values() for d in ds})
    try:
        extract_result(result, make_schema(template, dims, depends_on))
    except TemplateError as exc:
        raise AssertionError(str(exc)) from exc


# -- example jobs ---------------------------------------------------------------------------
#: Items the example job works on (its own dimension).
N_ITEMS = 6
#: The example job's `picked` variable depends on these space dims only.
EXAMPLE_DEPENDS_ON = {"picked": ("n_pick", "pick")}


def _pick(rng: np.random.Generator, k: int, params: Mapping[str, Any]) -> np.ndarray:
    # a prefix of one permutation: with nested=True, smaller picks are contained in larger
    return np.sort(rng.permutation(N_ITEMS)[: params["n_pick"]])


def example_space(
    seed: int = 2024,
    scales: Sequence[float] = (0.5, 1.0, 2.0),
    labels: Sequence[str] = ("x", "y"),
    n_picks: Sequence[int] = (1, 3),
    n_draws: int = 2,
) -> ParameterSpace:
    """A small space: ``scale`` (floats, units), ``label`` (strings), ``n_pick`` and
    ``pick``, a nested random draw of ``n_pick`` of ``N_ITEMS`` items."""
    return ParameterSpace(
        [
            Axis("scale", list(scales), units="m", long_name="noise scale"),
            Axis("label", list(labels)),
            Axis("n_pick", list(n_picks), units="1", long_name="number of picked items"),
            RandomAxis("pick", n_draws, _pick, depends_on=("n_pick",), nested=True),
        ],
        seed=seed,
    )


def example_template(constant: bool = False) -> xr.Dataset:
    """Template of :func:`example_job` (with ``weight`` if `constant`)."""
    item = np.arange(10, 10 + N_ITEMS)
    ds = xr.Dataset(
        {
            "mean": ("item", np.zeros(N_ITEMS), {"units": "m", "long_name": "sample mean"}),
            "spread": ((), np.float32(0), {"units": "m"}),
            "count": ((), np.int64(0)),
            "picked": ("item", np.zeros(N_ITEMS, dtype=bool)),
        },
        coords={"item": ("item", item, {"long_name": "item number"})},
    )
    if constant:
        ds["weight"] = ("item", np.zeros(N_ITEMS), {"long_name": "the same in every job"})
    return ds


def example_weight() -> np.ndarray:
    """The ``weight`` every :func:`example_job` returns with ``constant=True``."""
    return np.linspace(0.5, 1.5, N_ITEMS)


def example_job(
    params: Mapping[str, Any],
    seed: np.random.SeedSequence,
    *,
    n_samples: int = 64,
    sleep: float = 0.0,
    log_dir: str | None = None,
    fail_label: str | None = None,
    inconsistent: bool = False,
    constant: bool = False,
    runaway: tuple[float, str] | None = None,
    pid_dir: str | None = None,
    partial_label: str | None = None,
) -> xr.Dataset:
    """A deterministic job of ``(params, seed)``: sample means of scaled noise.

    Parameters
    ----------
    params : mapping
        ``scale`` (m), ``label``, ``n_pick`` and ``pick`` (indices of items).
    seed : numpy.random.SeedSequence
        The job's seed.
    n_samples : int
        Samples per item.
    sleep : float
        Seconds to sleep (to make the job slow without changing its result).
    log_dir : str, optional
        Directory where each execution leaves one empty file (to count them).
    fail_label : str, optional
        Raise ``ValueError`` for jobs with this ``label``.
    inconsistent : bool
        Make ``picked`` depend on ``scale`` too, breaking ``EXAMPLE_DEPENDS_ON`` (with
        `constant`: make ``weight`` depend on ``scale`` instead).
    constant : bool
        Also return ``weight`` (:func:`example_weight`), a variable the same in every
        job: declared to depend on no space dimension, it is stored once.
    partial_label : str, optional
        Jobs with this ``label`` fail after computing ``picked`` and ``count``: they raise
        :class:`~sweep.JobFailed` carrying those (``mean`` and ``spread`` NaN).
    runaway : (float, str), optional
        Jobs with this ``scale`` run away: ``"time"`` loops, ``"memory"`` grows, ``"exit"``
        ends the process, ``"gil"`` computes for ages without releasing the GIL.
    pid_dir : str, optional
        Directory where each execution leaves a file named by its process id.
    """
    if log_dir is not None:
        name = "-".join(map(str, seed.spawn_key)) + f".{uuid.uuid4().hex[:8]}"
        Path(log_dir, name).touch()
    if pid_dir is not None:
        Path(pid_dir, str(os.getpid())).touch()
    if runaway is not None and params["scale"] == runaway[0]:
        _run_away(runaway[1])
    if sleep:
        time.sleep(sleep)
    if params["label"] == fail_label:
        raise ValueError(f"label {fail_label!r} is refused")
    rng = np.random.default_rng(seed)
    x = params["scale"] * rng.standard_normal((N_ITEMS, n_samples))
    picked = np.zeros(N_ITEMS, dtype=bool)
    picked[params["pick"]] = True
    if inconsistent and not constant and params["scale"] > 1:
        picked[0] = not picked[0]
    out = xr.Dataset(
        {
            "mean": ("item", x.mean(axis=1)),
            "spread": ((), np.float32(x.std())),
            "count": ((), np.int64(picked.sum() * n_samples)),
            "picked": ("item", picked),
        },
        coords={"item": np.arange(10, 10 + N_ITEMS)},
    )
    if constant:
        weight = example_weight()
        if inconsistent and params["scale"] > 1:
            weight = weight * 2.0
        out["weight"] = ("item", weight)
    if params["label"] == partial_label:
        out["mean"][:], out["spread"][()] = np.nan, np.nan
        raise JobFailed(out, ArithmeticError(f"label {partial_label!r} diverged"))
    return out


def _run_away(kind: str) -> None:
    if kind == "exit":
        os._exit(7)
    if kind == "gil":  # a backtracking regex: C code that never releases the GIL
        re.fullmatch(r"(a+)+b", "a" * 64)
    held = []
    while True:
        if kind == "memory":
            held.append(np.ones(20 * 2**17))  # 20 MiB, touched
            time.sleep(0.01)


def trivial_template() -> xr.Dataset:
    """Template of :func:`trivial_job`: one float per job."""
    return xr.Dataset({"value": ((), 0.0)})


def trivial_job(params: Mapping[str, Any], seed: np.random.SeedSequence) -> dict[str, float]:
    """A job that does almost nothing (to measure the engine's own overhead)."""
    return {"value": float(seed.generate_state(1)[0])}


def threads_template() -> xr.Dataset:
    """Template of :func:`threads_job`."""
    return xr.Dataset({"threads": ((), 0.0), "blas_threads": ((), 0.0), "pid": ((), 0.0)})


def threads_job(params: Mapping[str, Any], seed: np.random.SeedSequence) -> dict[str, float]:
    """What a job was given: :func:`~sweep.job_threads`, its BLAS pools' threads (-1: none
    loaded), its pid."""
    from threadpoolctl import threadpool_info

    from ._threads import job_threads

    blas = [p["num_threads"] for p in threadpool_info() if p.get("user_api") == "blas"]
    return {
        "threads": float(job_threads()),
        "blas_threads": float(max(blas, default=-1)),
        "pid": float(os.getpid()),
    }


def busy_job(
    params: Mapping[str, Any], seed: np.random.SeedSequence, *, iterations: int = 200
) -> dict[str, float]:
    """A CPU-bound job (single-threaded numpy work; about 1 ms per iteration)."""
    x = np.random.default_rng(seed).standard_normal(20_000)
    for _ in range(iterations):
        x = np.sin(x) + 0.5 * np.cos(3.0 * x)
    return {"value": float(x.mean())}


def run_example(
    store: str | os.PathLike[str], job_fn: Any = example_job, **kwargs: Any
) -> SweepResult:
    """:func:`~sweep.run_sweep` of the example sweep into `store`.

    The space (:func:`example_space`), template (:func:`example_template`), fingerprint
    ``"cfg-1"`` and ``depends_on`` (:data:`EXAMPLE_DEPENDS_ON`) are the example's unless
    given as keywords (``space``, ``template``, ``fingerprint``, ``depends_on``); every
    other keyword goes to :func:`~sweep.run_sweep` (``scheduler``, ``client``, ...).
    """
    space = kwargs.pop("space", None)
    template = kwargs.pop("template", None)
    kwargs.setdefault("fingerprint", "cfg-1")
    kwargs.setdefault("depends_on", EXAMPLE_DEPENDS_ON)
    return run_sweep(
        example_space() if space is None else space,
        job_fn,
        store,
        example_template() if template is None else template,
        **kwargs,
    )
