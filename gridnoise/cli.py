"""The ``gridnoise`` command line: run sweeps of grid dynamics and read their stores.

Commands: ``grids``, ``grid``, ``example``, ``run``, ``config``, ``show``, ``export``,
``report``, ``verify``.

User mistakes (bad names, unreadable files, invalid configs) print one line
``gridnoise: error: ...`` and exit with code 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import signal
import sys
from pathlib import Path

__all__ = ["main", "UserError"]

log = logging.getLogger("gridnoise")


class UserError(Exception):
    """A mistake in the user's input: reported in one line, exit code 2."""


def _loaded_classes(*names: str) -> tuple[type[BaseException], ...]:
    """The exception classes ``module:Class`` of the modules imported so far.

    An exception of a module not imported yet cannot have been raised, so looking it up
    in ``sys.modules`` spares the imports (dask's, for the sweep engine's errors) that
    would otherwise delay a one-line message.
    """
    out: list[type[BaseException]] = []
    for name in names:
        module, _, cls = name.partition(":")
        if module in sys.modules:
            out.append(getattr(sys.modules[module], cls))
    return tuple(out)


def _user_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that are the user's mistake (those of modules imported so far)."""
    return (UserError,) + _loaded_classes(
        "gridnoise.grids._model:GridError",
        "gridnoise.inertia:InertiaFileError",
        "gridnoise.config:ConfigError",
        "sweep._errors:StoreMismatchError",
        "sweep._errors:StoreLockedError",
    )


def _engine_errors() -> tuple[type[BaseException], ...]:
    """The sweep engine's own failures (workers lost, ...): one line, not a traceback."""
    return _loaded_classes("sweep._errors:SweepError")


def _cmd_grids(args: argparse.Namespace) -> int:
    from gridnoise.grids import CATALOG

    rows = [
        (
            "name",
            "buses (raw)",
            "buses (prepared)",
            "branches (raw)",
            "generator buses",
            "licence",
            "source",
        )
    ]
    rows += [
        (
            c.name,
            f"{c.buses:,}",
            f"{c.prepared_buses:,}",
            f"{c.branches:,}",
            f"{c.generators:,}",
            c.licence,
            c.source,
        )
        for c in CATALOG.values()
    ]
    widths = [max(len(r[k]) for r in rows) for k in range(6)]
    for r in rows:
        print("  ".join(v.ljust(w) for v, w in zip(r[:6], widths, strict=True)) + "  " + r[6])
    print(
        "\nAlso: any MATPOWER .m case file (gridnoise grid path/to/case.m); synthetic "
        "ring, square lattice and random geometric graphs (gridnoise.grids)."
    )
    print(
        "PEGASE data are CC-BY-4.0: cite Josz et al., arXiv:1603.01533, and "
        "Fliscounakis et al., IEEE Trans. Power Syst. 28, 4909 (2013)."
    )
    return 0


def _cmd_grid(args: argparse.Namespace) -> int:
    from gridnoise.config import ConfigError, parse_inertia_label
    from gridnoise.summary import grid_summary

    try:
        inertia = parse_inertia_label(args.inertia)
    except ConfigError as exc:
        raise UserError(f"--inertia: {exc}") from None
    print(grid_summary(args.grid, kron=args.kron, merge_below=args.merge_below, inertia=inertia))
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse without abbreviated options (``--worker`` is not ``--workers``) and with
    its errors in one line, ``gridnoise: error: ...`` (exit code 2), as every user mistake."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        self.exit(2, f"gridnoise: error: {message} (see {self.prog} --help)\n")


class _Once(argparse.Action):
    """An option that takes one value and may be given once (argparse keeps the last)."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        seen = f"_given_{self.dest}"
        if getattr(namespace, seen, None):
            parser.error(f"{'/'.join(self.option_strings)} given twice")
        setattr(namespace, seen, option_string)
        setattr(namespace, self.dest, values)


def _add_verbosity(p: argparse.ArgumentParser, suffix: str = "") -> None:
    """``-v``/``-q`` on the main parser and on every subcommand (``verbose_sub``: argparse
    parses a subcommand into a namespace of its own; :func:`main` adds both counts)."""
    p.add_argument(
        "-v",
        "--verbose",
        action="count",
        dest="verbose" + suffix,
        default=0,
        help="more log output (-vv: also dask's and pandapower's)",
    )
    p.add_argument(
        "-q",
        "--quiet",
        action="count",
        dest="quiet" + suffix,
        default=0,
        help="errors only (no dashboard link)",
    )


def _parser() -> argparse.ArgumentParser:
    from gridnoise import __version__
    from gridnoise.options import KronMode

    p = _Parser(prog="gridnoise", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"gridnoise {__version__}")
    _add_verbosity(p)
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("grids", help="list the shipped grids")
    s.set_defaults(func=_cmd_grids)

    s = sub.add_parser("grid", help="summarise one grid after preparation")
    s.add_argument(
        "grid", help="shipped grid name, or a MATPOWER .m, pandapower .json or PyPSA .nc file"
    )
    s.add_argument(
        "--kron",
        action=_Once,
        default="negative",
        choices=[m.value for m in KronMode],
        help="Kron reduction (default: negative)",
    )
    s.add_argument(
        "--merge-below",
        action=_Once,
        type=float,
        default=None,
        metavar="X",
        help="merge buses joined by branches with |x| < X pu",
    )
    s.add_argument(
        "--inertia",
        action=_Once,
        default="homogeneous",
        metavar="PROFILE",
        help="inertia profile for the time scales, spelled as in a store's inertia "
        "labels: homogeneous (m=1, d=0.5), 'homogeneous(m=2,d=1)', realistic, "
        "'low_inertia(fraction=0.5)', kuramoto, 'file(path=machines.csv)'",
    )
    s.set_defaults(func=_cmd_grid)

    s = sub.add_parser("example", help="list the shipped example configs, or write one")
    s.add_argument("name", nargs="?", help="the config to write (without: list them)")
    s.add_argument("-o", "--output", help="file or folder to write to (default: ./NAME.yaml)")
    s.set_defaults(func=_cmd_example)

    _add_sweep_commands(sub)
    _add_verify_command(sub)
    for s in sub.choices.values():
        _add_verbosity(s, "_sub")
    return p


def _cmd_example(args: argparse.Namespace) -> int:
    from gridnoise.example_configs import describe, example_names, write_example

    if args.name is None:
        if args.output is not None:
            raise UserError(
                "-o: give the NAME of the config to write, e.g. gridnoise example quickstart"
            )
        names = example_names()
        width = max(map(len, names))
        for name in names:
            print(f"{name:<{width}}  {describe(name)}")
        return 0
    try:
        path = write_example(args.name, args.output)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    except FileExistsError as exc:
        raise UserError(f"{exc.filename} exists; not overwritten (remove it or give -o)") from None
    except OSError as exc:
        raise UserError(f"cannot write {exc.filename or args.output}: {exc.strerror}") from None
    print(f"wrote {path}; run it with: gridnoise run {path}")
    return 0


def _load(args: argparse.Namespace):
    """The config file with its overrides, parsed and validated: ``(cfg, text)``.

    Read first, before the pipeline's imports (dask, xarray, zarr, pandapower, numba), so
    that a mistake in the config is reported at once.
    """
    from gridnoise.overrides import load_effective

    return load_effective(args.config, args.overrides)


def _say_if_compiling(cfg, ctx, args: argparse.Namespace) -> None:
    """One line when the local workers will compile the kernels first (a cold cache)."""
    from gridnoise.dynamics import compile_seconds, kernels_cached
    from gridnoise.jobs import kind_for

    local = args.scheduler is None and (args.workers is not None or cfg.cluster is None)
    schemes = kind_for(cfg).schemes(cfg, ctx)
    if local and schemes and args.verbosity >= 0 and not kernels_cached(schemes):
        print(
            f"gridnoise: compiling kernels (first run only, about "
            f"{compile_seconds(schemes):.0f} s)…",
            flush=True,
        )


def _cmd_run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.scheduler is not None:
        raise UserError("give either --workers or --scheduler, not both")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: must be at least 1, got {args.workers}")
    loaded = _load(args)
    from gridnoise.jobs import (
        fingerprint,
        input_files,
        kind_for,
        prepare_sweep,
        repeat_warnings,
        sample_budgets,
        store_attributes,
        stored_placement_rule,
    )
    from sweep import DifferentSweepError, InputChangedError, TqdmProgress, run_sweep

    where = "scheduler" if args.scheduler else "local" if args.workers else "config"
    prepared = prepare_sweep(args.config, args.overrides, placement=where, loaded=loaded)
    store = Path(args.output) if args.output else Path(f"{prepared.cfg.name}.zarr")
    _check_output(store, "-o" if args.output else "name")
    rule = None if args.overwrite else stored_placement_rule(store)
    if rule is not None and rule != prepared.ctx.placement_rule:  # keep the store's draws
        log.warning(
            "%s: begun under placement rule %d (candidates: loads were the buses without "
            "generation, placements could repeat); resuming with its own placements "
            "(--overwrite starts afresh under rule %d)",
            store,
            rule,
            prepared.ctx.placement_rule,
        )
        prepared = prepare_sweep(args.config, args.overrides, placement=where, placement_rule=rule)
    cfg, ctx, space = prepared.cfg, prepared.ctx, prepared.space
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    attrs = store_attributes(prepared, args.overrides)
    depends = kind_for(cfg).store_depends_on(cfg, prepared.template)
    short = [b.warning() for b in sample_budgets(cfg, ctx) if not b.enough]
    short += repeat_warnings(space)
    print(f"gridnoise: {space.size} jobs on {ctx.grid.name} ({ctx.grid.n_buses} buses) -> {store}")
    _say_if_compiling(cfg, ctx, args)
    try:
        result = run_sweep(
            space,
            prepared.job_fn,
            store,
            prepared.template,
            attrs=attrs,
            fingerprint=fingerprint(cfg),
            depends_on=depends,
            workers=args.workers,
            scheduler=args.scheduler,
            cluster=None if (args.workers or args.scheduler) else cfg.cluster,
            overwrite=args.overwrite,
            progress=_WarnFirst(short, None if args.no_progress else TqdmProgress(desc=cfg.name)),
            limits=cfg.limits.job_limits(),
            inputs=input_files(cfg),
        )
    except DifferentSweepError as exc:
        raise UserError(_mismatch(store, cfg, exc)) from None
    except InputChangedError as exc:
        raise UserError(f"{exc.path} {exc.why}; rerun with --overwrite or restore it") from None
    print(result.summary())
    return 0 if result.ok else 1


class _WarnFirst:
    """A progress hook that logs ``lines`` (one warning each) when the sweep starts jobs.

    The engine calls it once it holds the store and the workers, before the first job:
    a store refused (locked, of another config) stays one error line, and a finished
    store, resumed, does not warn again.
    """

    def __init__(self, lines: list[str], inner=None) -> None:
        self.lines, self.inner = lines, inner

    def __call__(self, done: int, failed: int, total: int) -> None:
        if self.lines and done + failed < total:
            for line in self.lines:
                log.warning("%s", line)
        self.lines = []
        if self.inner is not None:
            self.inner(done, failed, total)

    def close(self) -> None:
        if self.inner is not None:
            self.inner.close()


def _mismatch(store: Path, cfg, exc) -> str:
    """One short line for a store of another sweep: which result-shaping keys differ."""
    from gridnoise.config import ConfigError, parse_config
    from gridnoise.jobs import result_keys

    try:
        stored = json.loads((store / "zarr.json").read_text())["attributes"]["config"]
        before = _flat(result_keys(parse_config(stored)))
    except (OSError, ValueError, KeyError, TypeError, ConfigError):
        before = {}
    now = _flat(result_keys(cfg))
    keys = sorted(k for k in before.keys() | now.keys() if before and before.get(k) != now.get(k))
    what = ", ".join(f"{k}: {before.get(k)!r} -> {now.get(k)!r}" for k in keys[:3])
    what += f" and {len(keys) - 3} more" if len(keys) > 3 else ""
    return (
        f"{store} holds a sweep of another config ({what or exc.why}); "
        "rerun with --overwrite to restart it, or choose another -o"
    )


def _flat(tree, prefix: str = "") -> dict:
    if not isinstance(tree, dict):
        return {prefix: tree}
    out: dict = {}
    for k, v in tree.items():
        out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def _check_output(store: Path, key: str = "-o") -> None:
    """The store path can be written: a folder (or nothing yet) in a writable folder, with a
    name the file system takes and no folder where its lock file goes. ``key`` names what
    gave the path (``-o``, or the config's ``name``) in the one-line error."""
    try:
        _check_output_path(store, key)
    except OSError as exc:  # a name too long, a loop of symbolic links, ...
        raise UserError(f"{key} {_shown(store)}: {exc.strerror or exc}") from None


def _check_output_path(store: Path, key: str) -> None:
    import tempfile

    from sweep import lock_path

    parent = store.absolute().parent
    lock = lock_path(store)
    longest = os.pathconf(parent if parent.is_dir() else "/", "PC_NAME_MAX")
    if len(os.fsencode(lock.name)) > longest:
        fix = "shorten it or give -o" if key == "name" else "shorten it"
        raise UserError(
            f"{key} {_shown(store)}: the store's name ({len(os.fsencode(store.name))} bytes, "
            f"{len(os.fsencode(lock.name))} with its lock file's '.lock') is longer than the "
            f"file system allows ({longest} bytes); {fix}"
        )
    if store.is_symlink() and not store.exists():
        raise UserError(
            f"{key} {_shown(store)}: a symbolic link to {os.readlink(store)}, which does not exist"
        )
    if store.exists() and not store.is_dir():
        raise UserError(f"{key} {_shown(store)}: a file is there, not a store folder")
    if not parent.is_dir():
        raise UserError(f"{key} {_shown(store)}: the folder {parent} does not exist")
    if lock.is_symlink() or (lock.exists() and not lock.is_file()):
        raise UserError(
            f"{key} {_shown(store)}: {lock.name}, where the store's lock file goes, is "
            f"{'a folder' if lock.is_dir() else 'not a plain file'}; remove it"
        )
    try:  # a real probe (root, read-only mounts): a temporary file, gone at once
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise UserError(
            f"{key} {_shown(store)}: cannot write in {parent} ({exc.strerror})"
        ) from None
    if store.is_dir() and not os.access(store, os.W_OK | os.X_OK):  # not touched before
        raise UserError(f"{key} {_shown(store)}: cannot write in {store} (permission denied)")


def _shown(path: Path, most: int = 100) -> str:
    """A path for a one-line message: shortened in the middle past ``most`` characters."""
    text = str(path)
    return text if len(text) <= most else f"{text[: most // 2 - 2]}...{text[-(most // 2 - 1) :]}"


def _check_scheduler(address: str, timeout: float = 5.0) -> None:
    """A dask scheduler answers at ``address`` (dask's handshake, within ``timeout`` s)."""
    from gridnoise._scheduler import SchedulerAddressError, check_scheduler

    try:
        check_scheduler(address, timeout)
    except SchedulerAddressError as exc:
        raise UserError(f"--scheduler: {exc}") from None


def _cmd_config(args: argparse.Namespace) -> int:
    loaded = _load(args)
    from gridnoise.jobs import prepare_sweep
    from gridnoise.overrides import dump_config

    print(dump_config(prepare_sweep(args.config, args.overrides, loaded=loaded).cfg), end="")
    return 0


def _readable_store(store: str):
    """The dataset of a sweep store to read (``show``, ``report``); one line if it is none."""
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


#: The store attributes ``gridnoise show`` lists (``--config`` adds the config's text).
_SHOWN_ATTRS = (
    "title",
    "grid",
    "grid_source",
    "grid_licence",
    "job",
    "noise_model",
    "noise_sigma",
    "source_candidates",
    "source_placement",
    "seed",
    "overrides",
)


def _cmd_show(args: argparse.Namespace) -> int:
    from sweep import summarize_store

    _readable_store(args.store)
    summary = summarize_store(args.store)
    print(summary.format(variables=False, attrs=_SHOWN_ATTRS))
    print(f"variables: {len(summary.variables)} (read them with xarray.open_zarr)")
    config = summary.attrs.get("config")
    if args.config and config:
        print("config: |")
        print("\n".join(f"  {line}" for line in str(config).rstrip("\n").splitlines()))
    elif config:
        print(f"config: {str(config).count(chr(10))} lines (gridnoise show {args.store} --config)")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from gridnoise.report import write_report

    ds = _readable_store(args.store)
    n_done, n_failed = int(ds["done"].sum()), int(ds["failed"].sum())
    if n_done == 0:
        raise UserError(
            f"{args.store}: no job has finished ({n_failed} failed, "
            f"{ds['done'].size - n_failed} not run): nothing to report"
        )
    out = Path(args.output) if args.output else Path(f"{Path(args.store).stem}-report")
    failures: list[str] = []
    for p in write_report(args.store, out, failures, format=args.format, dpi=args.dpi):
        print(p)
    if failures:
        print(
            f"gridnoise: report incomplete, {len(failures)} sections failed: "
            + "; ".join(failures),
            file=sys.stderr,
        )
        return 1
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from gridnoise.export import export_netcdf
    from sweep import read_runs

    ds = _readable_store(args.store)
    out = Path(args.output)
    _check_export_target(out, args.overwrite)
    try:
        export_netcdf(ds, out, read_runs(Path(args.store)))
    except (OSError, ValueError) as exc:
        raise UserError(f"{out}: export failed, nothing written ({exc})") from None
    done = int(ds["done"].sum())
    print(
        f"gridnoise: wrote {out} (NetCDF-4, {out.stat().st_size / 1e6:.3g} MB; "
        f"{done} of {ds['done'].size} jobs done)"
    )
    return 0


def _check_export_target(out: Path, overwrite: bool) -> None:
    """The export's file can be written: no folder there, a file only with --overwrite."""
    import tempfile

    if out.is_dir():
        raise UserError(f"{out}: a folder is there, not a file")
    if out.exists() and not overwrite:
        raise UserError(f"{out} exists: pass --overwrite to replace it")
    parent = out.absolute().parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise UserError(f"{out}: {parent} {what}")
    try:
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise UserError(f"{out}: cannot write in {parent} ({exc.strerror})") from None


def _add_sweep_commands(sub) -> None:
    """Register ``run``, ``config``, ``show``, ``export``, ``report`` on the CLI's subparsers."""
    s = sub.add_parser("run", help="run (or resume) a sweep from a YAML config")
    s.add_argument("config", help="sweep config (YAML), e.g. configs/quickstart.yaml")
    s.add_argument(
        "overrides",
        nargs="*",
        metavar="KEY=VALUE",
        help="override config keys (dotted keys, YAML values), e.g. "
        "noise.tau0=[1,2] simulation.realisations=32 inertia.0.m=2",
    )
    s.add_argument(
        "-o", "--output", action=_Once, help="Zarr store (default: NAME.zarr from the config)"
    )
    s.add_argument(
        "--workers",
        action=_Once,
        type=int,
        default=None,
        help="local worker processes (default: cores); with fewer jobs, one per job and "
        "the other cores as threads of each job's integration",
    )
    s.add_argument(
        "--scheduler",
        action=_Once,
        default=None,
        metavar="ADDRESS",
        help="join an existing dask scheduler, e.g. tcp://10.0.0.5:8786",
    )
    s.add_argument("--overwrite", action="store_true", help="discard an existing store and restart")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_run)

    s = sub.add_parser("config", help="print the effective, validated config (YAML)")
    s.add_argument("config", help="sweep config (YAML)")
    s.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="as for run")
    s.set_defaults(func=_cmd_config)

    s = sub.add_parser("show", help="print what a store holds (axes, done/failed, grid)")
    s.add_argument("store")
    s.add_argument("--config", action="store_true", help="print the store's full config too")
    s.set_defaults(func=_cmd_show)

    s = sub.add_parser("export", help="write a store as one NetCDF-4 file")
    s.add_argument("store")
    s.add_argument("output", help="the NetCDF file to write, e.g. quickstart.nc")
    s.add_argument("--overwrite", action="store_true", help="replace the file if it exists")
    s.set_defaults(func=_cmd_export)

    s = sub.add_parser("report", help="write figures and a Markdown summary of a store")
    s.add_argument("store")
    s.add_argument("-o", "--output", action=_Once, help="output folder (default: STORE-report)")
    s.add_argument(
        "--format",
        action=_Once,
        choices=FIGURE_FORMATS,
        default="png",
        help="figure file format: png (raster), pdf or svg (vector); default png",
    )
    s.add_argument(
        "--dpi",
        action=_Once,
        type=_positive_dpi,
        default=200,
        help="resolution of PNG figures in dots per inch (default 200)",
    )
    s.set_defaults(func=_cmd_report)


def _add_verify_command(sub) -> None:
    """Register ``verify`` on the CLI's subparsers."""
    s = sub.add_parser(
        "verify",
        help="check a store's metadata, coordinates, masks and data chunks; change nothing",
    )
    s.add_argument("store")
    s.set_defaults(func=_cmd_verify)


def _cmd_verify(args: argparse.Namespace) -> int:
    """Print one line per damaged part of a store: exit 0 if sound, 1 if damaged, 2 if the
    path is not a store."""
    from sweep import StoreMismatchError, check_store

    try:
        check = check_store(args.store)
    except StoreMismatchError as exc:
        raise UserError(str(exc)) from None
    for line in check.notes:
        print(f"gridnoise: note: {line}", file=sys.stderr)
    for line in check.problems:
        print(line)
    if check.ok:
        read = check.integrity.chunks_read if check.integrity is not None else 0
        print(f"{args.store}: sound ({read} chunks verified)")
        return 0
    print(
        f"gridnoise: {args.store}: {len(check.problems)} damaged; `gridnoise run CONFIG -o "
        f"{args.store}` repairs the metadata and recomputes the damaged jobs",
        file=sys.stderr,
    )
    return 1


#: ``gridnoise report --format`` choices (gridnoise.report.FORMATS, without importing it).
FIGURE_FORMATS = ("png", "pdf", "svg")


def _positive_dpi(text: str) -> float:
    """``--dpi``: a positive, finite number of dots per inch."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of dots per inch, got {text}")
    return value


class _StderrHandler(logging.StreamHandler):
    """A handler on whatever ``sys.stderr`` is when a record comes, not when it was made
    (``main`` called in-process, under redirected or captured streams, then called again)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, _value) -> None:
        pass


def _configure_logging(verbosity: int) -> None:
    """What the user sees: warnings (and the dashboard link) by default; ``-q`` errors only;
    ``-v`` gridnoise's and the sweep engine's progress; ``-vv`` their debug output and the
    third-party libraries' messages (dask, pandapower), silenced otherwise."""
    third_party = logging.INFO if verbosity >= 2 else logging.WARNING
    logging.basicConfig(
        level=logging.ERROR if verbosity < 0 else third_party,
        format="%(levelname)s %(name)s: %(message)s",
    )
    own = {-1: logging.ERROR, 0: logging.WARNING, 1: logging.INFO}.get(
        max(verbosity, -1), logging.DEBUG
    )
    for name in ("gridnoise", "sweep"):
        logging.getLogger(name).setLevel(own)
    link = logging.getLogger("sweep.dashboard")  # the dask dashboard's address
    link.setLevel(logging.INFO if verbosity >= 0 else logging.WARNING)
    if not link.handlers:
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("gridnoise: %(message)s"))
        link.addHandler(handler)
        link.propagate = False
    # dask configures its loggers at import (INFO by default); the CLI decides what the user
    # sees, in this process and in the worker processes it starts
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "info" if verbosity >= 2 else "error")


def _parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Parse the command line; ``verbosity`` is the count of ``-v`` minus that of ``-q``,
    before and after the subcommand; KEY=VALUE overrides may follow options."""
    parser = _parser()
    args, extra = parser.parse_known_args(argv)
    if extra and hasattr(args, "overrides") and not any(a.startswith("-") for a in extra):
        args.overrides = [*args.overrides, *extra]
    elif extra:
        _subparser(parser, args.command).error(f"unrecognized arguments: {' '.join(extra)}")
    args.verbosity = args.verbose + args.verbose_sub - args.quiet - args.quiet_sub
    return args


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    """The parser of one subcommand (its errors point to its own ``--help``)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[command]
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gridnoise`` console script."""
    try:
        args = _parse_args(argv)
        _configure_logging(args.verbosity)
        return int(args.func(args) or 0)
    except _user_errors() as exc:
        print(f"gridnoise: error: {exc}", file=sys.stderr)
        return 2
    except _engine_errors() as exc:  # not the user's mistake (exit 1), but no traceback
        print(f"gridnoise: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        if argv is None:  # the program: a second Ctrl-C while it exits is no traceback
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        print(f"gridnoise: interrupted{_resume_hint(exc)}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into a reader that closed (`| head`): no traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # the interpreter's last flush goes nowhere
        return 0


def _resume_hint(exc: KeyboardInterrupt) -> str:
    """What an interrupted sweep kept, and how to resume it."""
    from sweep import SweepInterrupted

    if not isinstance(exc, SweepInterrupted):
        return ""
    failed = f", {exc.failed} failed" if exc.failed else ""
    return (
        f": {exc.done} of {exc.total} jobs done{failed}, kept in {_shown(Path(exc.store))}; "
        "run the same command again to resume"
    )
