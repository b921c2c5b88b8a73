"""``gridnoise run``, ``show`` and ``report``: the sweep commands of the CLI."""

from __future__ import annotations

import argparse
import functools
import json
import logging
import os
import platform
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

__all__ = ["add_commands", "prepare_sweep", "versions"]

log = logging.getLogger("gridnoise")


def versions() -> dict[str, str]:
    """Versions of the packages that shape a result."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("gridnoise", "numpy", "scipy", "numba", "xarray", "zarr", "dask",
                "distributed", "pandapower"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            pass
    return out


def prepare_sweep(config_path: str | os.PathLike, overrides: Sequence[str] = ()):
    """Validate a config against its grid: ``(cfg, text, ctx, space, template, job_fn)``.

    ``text`` is the effective config (the file with ``KEY=VALUE`` ``overrides`` applied,
    :mod:`gridnoise.overrides`); the jobs get it. Everything that can be wrong with a
    config is found here, before a store exists.
    """
    from gridnoise.job import (
        build_space,
        context,
        job_config_text,
        job_template,
        run_job,
        validate_for_grid,
    )
    from gridnoise.overrides import load_effective

    cfg, text = load_effective(config_path, overrides)
    job_text = job_config_text(text)  # workers never see `cluster:` (nor report, limits)
    ctx = context(job_text)
    validate_for_grid(cfg, ctx)
    space = build_space(cfg, ctx)
    template = job_template(ctx.cfg, ctx)
    return cfg, text, ctx, space, template, functools.partial(run_job, config_text=job_text)


def _cmd_run(args: argparse.Namespace) -> int:
    from gridnoise.cli import UserError
    from gridnoise.job import store_attrs, store_depends_on
    from sweep import DifferentSweepError, TqdmProgress, run_sweep

    if args.workers is not None and args.scheduler is not None:
        raise UserError("give either --workers or --scheduler, not both")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: must be at least 1, got {args.workers}")
    cfg, text, ctx, space, template, job_fn = prepare_sweep(args.config, args.overrides)
    store = Path(args.output) if args.output else Path(f"{cfg.name}.zarr")
    attrs = {
        "config": text, "overrides": json.dumps(list(args.overrides)), "seed": cfg.seed, "grid": ctx.grid.name,
        "grid_source": ctx.grid.metadata.get("source", ""),
        "grid_licence": ctx.grid.metadata.get("licence", ""),
        "grid_citation": ctx.grid.metadata.get("citation", ""),
        **store_attrs(cfg, ctx),
        "versions": json.dumps(versions(), sort_keys=True), "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    depends = store_depends_on(cfg, template)
    print(f"gridnoise: {space.size} jobs on {ctx.grid.name} ({ctx.grid.n_buses} buses) -> {store}")
    try:
        result = run_sweep(
            space, job_fn, store, template, attrs=attrs, fingerprint=_fingerprint(text),
            depends_on=depends, workers=args.workers, scheduler=args.scheduler,
            cluster=None if (args.workers or args.scheduler) else cfg.cluster,
            overwrite=args.overwrite,
            progress=None if args.no_progress else TqdmProgress(desc=cfg.name),
            limits=cfg.limits.job_limits(),
        )
    except DifferentSweepError as exc:
        raise UserError(f"{exc.store} holds a different sweep ({exc.why}); "
                        "--overwrite restarts it, -o picks another store") from None
    print(result.summary())
    return 0 if result.ok else 1


def _fingerprint(text: str) -> str:
    """Identity of a config's results: its parsed content without the execution keys.

    Comments, layout, defaults spelt out, and ``cluster:``, ``report:`` (but ``report.map``)
    and ``limits:`` do not count, so a store moves between placements.
    """
    import hashlib
    import json

    from gridnoise.config import parse_config
    from gridnoise.job import EXECUTION_KEYS, job_config_text

    cfg = parse_config(job_config_text(text))
    dump = {k: v for k, v in cfg.model_dump(mode="json").items() if k not in EXECUTION_KEYS}
    if cfg.report.map:
        dump["report"] = {"map": True}
    return hashlib.sha256(json.dumps(dump, sort_keys=True).encode()).hexdigest()[:16]


def _cmd_config(args: argparse.Namespace) -> int:
    from gridnoise.overrides import dump_config

    cfg, _text, _ctx, _space, _template, _job = prepare_sweep(args.config, args.overrides)
    print(dump_config(cfg), end="")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from gridnoise.cli import UserError
    from sweep import summarize_store

    if not Path(args.store).exists():
        raise UserError(f"{args.store}: no such store")
    print(summarize_store(args.store))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from gridnoise.cli import UserError
    from gridnoise.report import write_report

    if not Path(args.store).exists():
        raise UserError(f"{args.store}: no such store")
    out = Path(args.output) if args.output else Path(f"{Path(args.store).stem}-report")
    failures: list[str] = []
    for p in write_report(args.store, out, failures):
        print(p)
    if failures:
        print(f"gridnoise: report incomplete, {len(failures)} sections failed: "
              + "; ".join(failures), file=sys.stderr)
        return 1
    return 0


def add_commands(sub) -> None:
    """Register ``run``, ``config``, ``show``, ``report`` on the CLI's subparsers."""
    s = sub.add_parser("run", help="run (or resume) a sweep from a YAML config")
    s.add_argument("config", help="sweep config (YAML), e.g. configs/quickstart.yaml")
    s.add_argument("overrides", nargs="*", metavar="KEY=VALUE",
                   help="override config keys (dotted keys, YAML values), e.g. "
                        "noise.tau0=[1,2] simulation.realisations=32 inertia.0.m=2")
    s.add_argument("-o", "--output", help="Zarr store (default: NAME.zarr from the config)")
    s.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="join an existing dask scheduler, e.g. tcp://10.0.0.5:8786")
    s.add_argument("--overwrite", action="store_true", help="discard an existing store and restart")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_run)

    s = sub.add_parser("config", help="print the effective, validated config (YAML)")
    s.add_argument("config", help="sweep config (YAML)")
    s.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="as for run")
    s.set_defaults(func=_cmd_config)

    s = sub.add_parser("show", help="print what a store holds (axes, done/failed, config)")
    s.add_argument("store")
    s.set_defaults(func=_cmd_show)

    s = sub.add_parser("report", help="write figures and a Markdown summary of a store")
    s.add_argument("store")
    s.add_argument("-o", "--output", help="output folder (default: STORE-report)")
    s.set_defaults(func=_cmd_report)
