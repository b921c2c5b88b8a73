"""The ``gridnoise`` command line: ``grids``, ``grid``, ``run``, ``config``, ``show``, ``report``.

User mistakes (bad names, unreadable files, invalid configs) print one line
``gridnoise: error: ...`` and exit with code 2, without a traceback.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys

__all__ = ["main", "UserError"]

log = logging.getLogger("gridnoise")


class UserError(Exception):
    """A mistake in the user's input: reported in one line, exit code 2."""


def _user_errors() -> tuple[type[BaseException], ...]:
    errors: list[type[BaseException]] = [UserError]
    from gridnoise.grids import GridError
    from gridnoise.inertia import InertiaFileError

    errors += [GridError, InertiaFileError]
    try:
        from gridnoise.config import ConfigError

        errors.append(ConfigError)
    except ImportError:
        pass
    try:
        from sweep import StoreLockedError, StoreMismatchError

        errors += [StoreMismatchError, StoreLockedError]
    except ImportError:
        pass
    return tuple(errors)


def _cmd_grids(args: argparse.Namespace) -> int:
    from gridnoise.grids import CATALOG

    rows = [("name", "buses (raw)", "buses (prepared)", "branches (raw)", "generator buses",
             "licence", "source")]
    rows += [(c.name, f"{c.buses:,}", f"{c.prepared_buses:,}", f"{c.branches:,}",
              f"{c.generators:,}", c.licence, c.source) for c in CATALOG.values()]
    widths = [max(len(r[k]) for r in rows) for k in range(6)]
    for r in rows:
        print("  ".join(v.ljust(w) for v, w in zip(r[:6], widths, strict=True)) + "  " + r[6])
    print("\nAlso: any MATPOWER .m case file (gridnoise grid path/to/case.m); synthetic "
          "ring, square lattice and random geometric graphs (gridnoise.grids).")
    print("PEGASE data are CC-BY-4.0: cite Josz et al., arXiv:1603.01533, and "
          "Fliscounakis et al., IEEE Trans. Power Syst. 28, 4909 (2013).")
    return 0


def _cmd_grid(args: argparse.Namespace) -> int:
    from gridnoise.config import ConfigError, parse_inertia_label
    from gridnoise.summary import grid_summary

    try:
        inertia = parse_inertia_label(args.inertia)
    except ConfigError as exc:
        raise UserError(f"--inertia: {exc}") from None
    print(grid_summary(args.grid, kron=args.kron, merge_below=args.merge_below,
                       inertia=inertia))
    return 0


def _add_verbosity(p: argparse.ArgumentParser, suffix: str = "") -> None:
    """``-v``/``-q`` on the main parser and on every subcommand (``verbose_sub``: argparse
    parses a subcommand into a namespace of its own; :func:`main` adds both counts)."""
    p.add_argument("-v", "--verbose", action="count", dest="verbose" + suffix, default=0,
                   help="more log output (-vv: also dask's and pandapower's)")
    p.add_argument("-q", "--quiet", action="count", dest="quiet" + suffix, default=0,
                   help="errors only (no dashboard link)")


def _parser() -> argparse.ArgumentParser:
    from gridnoise import __version__
    from gridnoise.options import KronMode

    p = argparse.ArgumentParser(prog="gridnoise", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"gridnoise {__version__}")
    _add_verbosity(p)
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("grids", help="list the shipped grids")
    s.set_defaults(func=_cmd_grids)

    s = sub.add_parser("grid", help="summarise one grid after preparation")
    s.add_argument("grid", help="shipped grid name or MATPOWER .m file")
    s.add_argument("--kron", default="negative", choices=[m.value for m in KronMode],
                   help="Kron reduction (default: negative)")
    s.add_argument("--merge-below", type=float, default=None, metavar="X",
                   help="merge buses joined by branches with |x| < X pu")
    s.add_argument("--inertia", default="homogeneous", metavar="PROFILE",
                   help="inertia profile for the time scales, spelled as in a store's inertia "
                        "labels: homogeneous (m=1, d=0.5), 'homogeneous(m=2,d=1)', realistic, "
                        "'low_inertia(fraction=0.5)', kuramoto, 'file(path=machines.csv)'")
    s.set_defaults(func=_cmd_grid)

    _add_sweep_commands(sub)
    for s in sub.choices.values():
        _add_verbosity(s, "_sub")
    return p


def _add_sweep_commands(sub) -> None:
    try:
        from gridnoise import _cli_sweep
    except ImportError:  # sweep commands not available in this build
        return
    _cli_sweep.add_commands(sub)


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
    logging.basicConfig(level=logging.ERROR if verbosity < 0 else third_party,
                        format="%(levelname)s %(name)s: %(message)s")
    own = {-1: logging.ERROR, 0: logging.WARNING, 1: logging.INFO}.get(
        max(verbosity, -1), logging.DEBUG)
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
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    args.verbosity = args.verbose + args.verbose_sub - args.quiet - args.quiet_sub
    return args


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gridnoise`` console script."""
    args = _parse_args(argv)
    _configure_logging(args.verbosity)
    try:
        return int(args.func(args) or 0)
    except _user_errors() as exc:
        print(f"gridnoise: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gridnoise: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    # `python -m gridnoise.cli`: run the imported module's main, whose UserError is the one
    # the sweep commands raise (this file's own copy, __main__.UserError, is another class)
    from gridnoise.cli import main as _main

    sys.exit(_main())
