"""From a config file to what the sweep engine runs: one parse, one validation, one kind."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from typing import Any, NamedTuple

import xarray as xr

from gridnoise.config import SweepConfig, parse_config
from gridnoise.jobs._context import (
    EXECUTION_KEYS,
    JobContext,
    build_context,
    job_config,
    job_config_text,
)
from gridnoise.jobs._kind import kind_for

__all__ = [
    "PreparedSweep",
    "fingerprint",
    "input_files",
    "prepare_sweep",
    "result_keys",
    "store_attributes",
    "versions",
]


class PreparedSweep(NamedTuple):
    """A validated sweep, ready to run: unpacks as ``cfg, text, ctx, space, template, job_fn``.

    ``cfg`` is the effective config (with its execution keys), ``text`` its YAML text,
    ``ctx.cfg`` the config the jobs see, ``job_fn(params, seed)`` the kind's job.
    """

    cfg: SweepConfig
    text: str
    ctx: JobContext
    space: Any
    template: xr.Dataset
    job_fn: Callable[..., xr.Dataset]


def prepare_sweep(config_path: str | os.PathLike, overrides: Sequence[str] = ()) -> PreparedSweep:
    """Validate a config against its grid: ``(cfg, text, ctx, space, template, job_fn)``.

    ``text`` is the effective config (the file with ``KEY=VALUE`` ``overrides`` applied,
    :mod:`gridnoise.overrides`); the jobs get it without its execution keys
    (:func:`~gridnoise.jobs.job_config_text`). The config is parsed once here; every worker
    parses the job text once per process (:func:`~gridnoise.jobs.context`). Everything that
    can be wrong with a config is found here, before a store exists.

    Raises
    ------
    gridnoise.config.ConfigError
        For an invalid config, naming the key.
    """
    from gridnoise.overrides import load_effective

    cfg, text = load_effective(config_path, overrides)
    kind = kind_for(cfg)
    ctx = build_context(job_config(cfg))
    kind.validate_for_grid(cfg, ctx)
    space = kind.build_space(cfg, ctx)
    template = kind.job_template(ctx.cfg, ctx)
    # workers never see `cluster:` (nor report, limits)
    job_fn = functools.partial(kind.run, config_text=job_config_text(text))
    return PreparedSweep(cfg, text, ctx, space, template, job_fn)


def result_keys(cfg: SweepConfig) -> dict:
    """The parsed config without its execution keys (but ``report.map``, which shapes results)."""
    dump = {k: v for k, v in cfg.model_dump(mode="json").items() if k not in EXECUTION_KEYS}
    if isinstance(dump.get("simulation"), dict):  # the cache block: same bits whatever it is
        dump["simulation"].pop("block", None)
    if cfg.report.map:
        dump["report"] = {"map": True}
    return dump


def fingerprint(cfg: SweepConfig | str) -> str:
    """Identity of a config's results: its parsed content without the execution keys.

    Comments, layout, defaults spelt out, and ``cluster:``, ``report:`` (but ``report.map``)
    and ``limits:`` do not count, so a store moves between placements.

    Parameters
    ----------
    cfg : SweepConfig or str
        A parsed config, or its YAML text.
    """
    if isinstance(cfg, str):
        cfg = parse_config(cfg)
    return hashlib.sha256(json.dumps(result_keys(cfg), sort_keys=True).encode()).hexdigest()[:16]


def input_files(cfg: SweepConfig) -> tuple[str, ...]:
    """The files a config names, as it names them: the case file (``grid.file``) and
    every inertia profile's CSV (``inertia[k].path``).

    Not part of :func:`fingerprint` (which names them, not their contents): the engine
    records their SHA-256 beside it and refuses to resume a store from edited ones
    (``sweep.run_sweep(inputs=...)``).
    """
    files = [str(cfg.grid.file)] if cfg.grid.file is not None else []
    files += [str(i.path) for i in cfg.inertia if i.path is not None]
    return tuple(dict.fromkeys(files))


def versions() -> dict[str, str]:
    """Versions of the packages that shape a result."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in (
        "gridnoise",
        "numpy",
        "scipy",
        "numba",
        "xarray",
        "zarr",
        "dask",
        "distributed",
        "pandapower",
    ):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            pass
    return out


def store_attributes(sweep: PreparedSweep, overrides: Sequence[str] = ()) -> dict:
    """The store's attributes: the effective config, seed, grid provenance, kind, versions."""
    cfg, ctx = sweep.cfg, sweep.ctx
    meta = ctx.grid.metadata
    return {
        "config": sweep.text,
        "overrides": json.dumps(list(overrides)),
        "seed": cfg.seed,
        "grid": ctx.grid.name,
        "grid_source": meta.get("source", ""),
        "grid_licence": meta.get("licence", ""),
        "grid_citation": meta.get("citation", ""),
        **kind_for(cfg).store_attrs(cfg, ctx),
        "versions": json.dumps(versions(), sort_keys=True),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }
