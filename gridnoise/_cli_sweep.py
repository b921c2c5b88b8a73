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
    _check_output(store)
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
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
        raise UserError(_mismatch(store, cfg, exc)) from None
    print(result.summary())
    return 0 if result.ok else 1


def _mismatch(store: Path, cfg, exc) -> str:
    """One short line for a store of another sweep: which result-shaping keys differ."""
    from gridnoise.config import ConfigError, parse_config

    try:
        stored = json.loads((store / "zarr.json").read_text())["attributes"]["config"]
        before = _flat(_result_keys(parse_config(stored)))
    except (OSError, ValueError, KeyError, TypeError, ConfigError):
        before = {}
    now = _flat(_result_keys(cfg))
    keys = sorted(k for k in before.keys() | now.keys() if before and before.get(k) != now.get(k))
    what = ", ".join(f"{k}: {before.get(k)!r} -> {now.get(k)!r}" for k in keys[:3])
    what += f" and {len(keys) - 3} more" if len(keys) > 3 else ""
    return (f"{store} holds a sweep of another config ({what or exc.why}); "
            "rerun with --overwrite to restart it, or choose another -o")


def _flat(tree, prefix: str = "") -> dict:
    if not isinstance(tree, dict):
        return {prefix: tree}
    out: dict = {}
    for k, v in tree.items():
        out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def _check_output(store: Path) -> None:
    """The store path can be written: a folder (or nothing yet) in a writable folder."""
    import tempfile

    from gridnoise.cli import UserError

    if store.exists() and not store.is_dir():
        raise UserError(f"-o {store}: a file is there, not a store folder")
    parent = store.absolute().parent
    if not parent.is_dir():
        raise UserError(f"-o {store}: the folder {parent} does not exist")
    try:  # a real probe (root, read-only mounts): a temporary file, gone at once
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise UserError(f"-o {store}: cannot write in {parent} ({exc.strerror})") from None
    if store.is_dir() and not os.access(store, os.W_OK | os.X_OK):  # not touched before
        raise UserError(f"-o {store}: cannot write in {store} (permission denied)")


def _check_scheduler(address: str, timeout: float = 5.0) -> None:
    """The scheduler address is well-formed and (for tcp/tls) accepts connections."""
    import socket

    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    from gridnoise.cli import UserError

    try:
        scheme, location = parse_address(address)
        get_backend(scheme)
        host, port = parse_host_port(location) if scheme in ("tcp", "tls") else (None, None)
    except ValueError as exc:
        raise UserError(f"--scheduler: {address!r} is not a scheduler address, e.g. "
                        f"tcp://10.0.0.5:8786 ({exc})") from None
    if host is None:
        return
    try:
        socket.create_connection((host or "127.0.0.1", port), timeout=timeout).close()
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise UserError(f"--scheduler: cannot reach {address} ({reason}); is the scheduler "
                        "running?") from None


def _fingerprint(text: str) -> str:
    """Identity of a config's results: its parsed content without the execution keys.

    Comments, layout, defaults spelt out, and ``cluster:``, ``report:`` (but ``report.map``)
    and ``limits:`` do not count, so a store moves between placements.
    """
    import hashlib

    from gridnoise.config import parse_config

    dump = _result_keys(parse_config(text))
    return hashlib.sha256(json.dumps(dump, sort_keys=True).encode()).hexdigest()[:16]


def _result_keys(cfg) -> dict:
    """The parsed config without its execution keys (but ``report.map``, which shapes results)."""
    from gridnoise.job import EXECUTION_KEYS

    dump = {k: v for k, v in cfg.model_dump(mode="json").items() if k not in EXECUTION_KEYS}
    if cfg.report.map:
        dump["report"] = {"map": True}
    return dump


def _cmd_config(args: argparse.Namespace) -> int:
    from gridnoise.overrides import dump_config

    cfg, _text, _ctx, _space, _template, _job = prepare_sweep(args.config, args.overrides)
    print(dump_config(cfg), end="")
    return 0


def _readable_store(store: str):
    """The dataset of a sweep store to read (``show``, ``report``); one line if it is none."""
    from gridnoise.cli import UserError
    from sweep import open_store

    path = Path(store)
    if not path.exists():
        raise UserError(f"{store}: no such store")
    if not path.is_dir():
        raise UserError(f"{store}: a file, not a sweep store (a folder written by gridnoise run)")
    try:
        meta = json.loads((path / "zarr.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"{store}: not a sweep store (no zarr.json)") from None
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise UserError(f"{store}: zarr.json is corrupt ({exc})") from None
    if not isinstance(meta, dict) or "sweep_fingerprint" not in meta.get("attributes", {}):
        raise UserError(f"{store}: not a sweep store (a Zarr store not written by gridnoise run)")
    try:
        ds = open_store(path)
        ds["done"].values, ds["failed"].values  # noqa: B018 (read the masks once)
    except (OSError, ValueError, KeyError) as exc:
        raise UserError(f"{store}: cannot read the store ({type(exc).__name__}: {exc})") from None
    return ds


def _cmd_show(args: argparse.Namespace) -> int:
    from sweep import summarize_store

    _readable_store(args.store)
    print(summarize_store(args.store))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from gridnoise.cli import UserError
    from gridnoise.report import write_report

    ds = _readable_store(args.store)
    n_done, n_failed = int(ds["done"].sum()), int(ds["failed"].sum())
    if n_done == 0:
        raise UserError(f"{args.store}: no job has finished ({n_failed} failed, "
                        f"{ds['done'].size - n_failed} not run): nothing to report")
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
