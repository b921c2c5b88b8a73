"""The ``gridnoise`` command line: ``grids``, ``grid``, ``run``, ``config``, ``show``, ``report``.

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


def _user_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that are the user's mistake (imported when one is caught)."""
    from gridnoise.config import ConfigError
    from gridnoise.grids import GridError
    from gridnoise.inertia import InertiaFileError
    from sweep import StoreLockedError, StoreMismatchError

    return (
        UserError,
        GridError,
        InertiaFileError,
        ConfigError,
        StoreMismatchError,
        StoreLockedError,
    )


def _engine_errors() -> tuple[type[BaseException], ...]:
    """The sweep engine's own failures (workers lost, ...): one line, not a traceback."""
    from sweep import SweepError

    return (SweepError,)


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
    s.add_argument("grid", help="shipped grid name or MATPOWER .m file")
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

    _add_sweep_commands(sub)
    for s in sub.choices.values():
        _add_verbosity(s, "_sub")
    return p


def _cmd_run(args: argparse.Namespace) -> int:
    from gridnoise.jobs import (
        fingerprint,
        kind_for,
        prepare_sweep,
        sample_budgets,
        store_attributes,
    )
    from sweep import DifferentSweepError, TqdmProgress, run_sweep

    if args.workers is not None and args.scheduler is not None:
        raise UserError("give either --workers or --scheduler, not both")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: must be at least 1, got {args.workers}")
    prepared = prepare_sweep(args.config, args.overrides)
    cfg, ctx, space = prepared.cfg, prepared.ctx, prepared.space
    store = Path(args.output) if args.output else Path(f"{cfg.name}.zarr")
    _check_output(store, "-o" if args.output else "name")
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    attrs = store_attributes(prepared, args.overrides)
    depends = kind_for(cfg).store_depends_on(cfg, prepared.template)
    short = [b.warning() for b in sample_budgets(cfg, ctx) if not b.enough]
    print(f"gridnoise: {space.size} jobs on {ctx.grid.name} ({ctx.grid.n_buses} buses) -> {store}")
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
        )
    except DifferentSweepError as exc:
        raise UserError(_mismatch(store, cfg, exc)) from None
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
    """The scheduler address is well-formed and (for tcp/tls) accepts connections."""
    import socket

    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    try:
        scheme, location = parse_address(address)
        get_backend(scheme)
        host, port = parse_host_port(location) if scheme in ("tcp", "tls") else (None, None)
    except ValueError as exc:
        raise UserError(
            f"--scheduler: {address!r} is not a scheduler address, e.g. tcp://10.0.0.5:8786 ({exc})"
        ) from None
    if host is None:
        return
    try:
        socket.create_connection((host or "127.0.0.1", port), timeout=timeout).close()
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise UserError(
            f"--scheduler: cannot reach {address} ({reason}); is the scheduler running?"
        ) from None


def _cmd_config(args: argparse.Namespace) -> int:
    from gridnoise.jobs import prepare_sweep
    from gridnoise.overrides import dump_config

    print(dump_config(prepare_sweep(args.config, args.overrides).cfg), end="")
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


def _cmd_show(args: argparse.Namespace) -> int:
    from sweep import summarize_store

    _readable_store(args.store)
    print(summarize_store(args.store))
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


def _add_sweep_commands(sub) -> None:
    """Register ``run``, ``config``, ``show``, ``report`` on the CLI's subparsers."""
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

    s = sub.add_parser("show", help="print what a store holds (axes, done/failed, config)")
    s.add_argument("store")
    s.set_defaults(func=_cmd_show)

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
