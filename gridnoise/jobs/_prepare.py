"""From a config file to what the sweep engine runs: one parse, one validation, one kind."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, NamedTuple

import xarray as xr

from gridnoise.config import SweepConfig, parse_config
from gridnoise.contract import CONVENTIONS
from gridnoise.jobs._context import (
    EXECUTION_KEYS,
    PLACEMENT_RULE,
    JobContext,
    build_context,
    job_config,
    job_config_text,
)
from gridnoise.jobs._costs import check_job_cost, check_space
from gridnoise.jobs._kind import kind_for

__all__ = [
    "PreparedSweep",
    "fingerprint",
    "input_files",
    "prepare_sweep",
    "repeat_warnings",
    "result_keys",
    "stored_placement_rule",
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


def prepare_sweep(
    config_path: str | os.PathLike,
    overrides: Sequence[str] = (),
    *,
    placement: str = "config",
    placement_rule: int = PLACEMENT_RULE,
    loaded: tuple[SweepConfig, str] | None = None,
) -> PreparedSweep:
    """Validate a config against its grid: ``(cfg, text, ctx, space, template, job_fn)``.

    ``text`` is the effective config (the file with ``KEY=VALUE`` ``overrides`` applied,
    :mod:`gridnoise.overrides`); the jobs get it without its execution keys
    (:func:`~gridnoise.jobs.job_config_text`). The config is parsed once here; every worker
    parses the job text once per process (:func:`~gridnoise.jobs.context`). Everything that
    can be wrong with a config is found here, before a store exists, costs included: a
    space too large to plan, a job that cannot finish within ``limits.job_seconds`` or fit
    a worker's memory (:mod:`gridnoise.jobs._costs`; ``placement`` says where the workers
    run, for their memory: ``"config"``, ``"local"`` or ``"scheduler"``).
    ``placement_rule`` (:data:`~gridnoise.jobs.PLACEMENT_RULE`) is how random placements
    are drawn: 1 for a store begun before that rule (its ``source_placement_rule``
    attribute missing).

    ``loaded`` is what :func:`gridnoise.overrides.load_effective` returned for
    ``config_path`` and ``overrides``, where the caller has read the config already (the
    command line does, before its heavy imports); it is not parsed again.

    Raises
    ------
    gridnoise.config.ConfigError
        For an invalid config, naming the key.
    """
    from gridnoise.overrides import load_effective

    cfg, text = loaded if loaded is not None else load_effective(config_path, overrides)
    kind = kind_for(cfg)
    ctx = build_context(job_config(cfg), placement_rule)
    kind.validate_for_grid(cfg, ctx)
    space = kind.build_space(cfg, ctx)
    check_space(space)  # sizes only: before anything per job or per draw
    check_job_cost(cfg, kind.job_cost(cfg, ctx), placement)  # before the result's arrays
    template = kind.job_template(ctx.cfg, ctx)
    # workers never see `cluster:` (nor report, limits)
    base = Path(config_path).absolute().parent  # the folder relative paths are read from
    job_fn = functools.partial(kind.run, config_text=job_config_text(text, base))
    return PreparedSweep(cfg, text, ctx, space, template, job_fn)


def stored_placement_rule(store: str | os.PathLike) -> int | None:
    """The placement rule of an existing store's random placements: its
    ``source_placement_rule`` attribute, 1 where a store of random placements has none
    (begun before the rule was recorded), None where there is no such store."""
    try:
        meta = json.loads((Path(store) / "zarr.json").read_text(encoding="utf-8"))
        attrs = meta["attributes"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not isinstance(attrs, dict) or "source_candidates" not in attrs:
        return None
    return int(attrs.get("source_placement_rule", 1))


def repeat_warnings(space) -> list[str]:
    """One line per random axis whose draws repeat (:meth:`sweep.ParameterSpace.repeated_draws`)."""
    lines = []
    for axis, counts in space.repeated_draws().items():
        where = ", ".join(f"{'/'.join(map(str, k))}: {n}" for k, n in counts.items())
        lines.append(
            f"sources.placements: {sum(counts.values())} random placements repeat an earlier "
            f"source set (by {' '.join(space[axis].depends_on)}, {where}): the candidates "
            "give fewer sets than placements"
        )
    return lines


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
    """The files a config names, as the loaders read them (absolute paths): the grid file
    (``grid.file``, ``grid.pandapower`` or ``grid.pypsa``) and every inertia profile's
    CSV (``inertia[k].path``).

    Not part of :func:`fingerprint` (which names them, not their contents): the engine
    records their SHA-256 beside it and refuses to resume a store from edited ones
    (``sweep.run_sweep(inputs=...)``).
    """
    files = [str(cfg.grid.path)] if cfg.grid.path is not None else []
    files += [str(i.params()["path"]) for i in cfg.inertia if i.path is not None]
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
        "Conventions": CONVENTIONS,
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
