"""The ``gridnoise`` command line: ``grids``, ``grid``, ``run``, ``show``, ``report``.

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
    from gridnoise.grids._catalog import CATALOG

    rows = [("name", "buses", "branches", "generators", "licence", "source")]
    rows += [(c.name, str(c.buses), str(c.branches), str(c.generators), c.licence, c.source)
             for c in CATALOG.values()]
    widths = [max(len(r[k]) for r in rows) for k in range(5)]
    for r in rows:
        print("  ".join(v.ljust(w) for v, w in zip(r[:5], widths, strict=True)) + "  " + r[5])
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


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gridnoise", description=__doc__.splitlines()[0])
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("grids", help="list the shipped grids")
    s.set_defaults(func=_cmd_grids)

    s = sub.add_parser("grid", help="summarise one grid after preparation")
    s.add_argument("grid", help="shipped grid name or MATPOWER .m file")
    s.add_argument("--kron", default="negative",
                   choices=["negative", "zero_injection", "generators", "none"],
                   help="Kron reduction (default: negative)")
    s.add_argument("--merge-below", type=float, default=None, metavar="X",
                   help="merge buses joined by branches with |x| < X pu")
    s.add_argument("--inertia", default="homogeneous", metavar="PROFILE",
                   help="inertia profile for the time scales, spelled as in a store's inertia "
                        "labels: homogeneous (m=1, d=0.5), 'homogeneous(m=2,d=1)', realistic, "
                        "'low_inertia(fraction=0.5)', kuramoto, 'file(path=machines.csv)'")
    s.set_defaults(func=_cmd_grid)

    _add_sweep_commands(sub)
    return p


def _add_sweep_commands(sub) -> None:
    try:
        from gridnoise import _cli_sweep
    except ImportError:  # sweep commands not available in this build
        return
    _cli_sweep.add_commands(sub)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gridnoise`` console script."""
    args = _parser().parse_args(argv)
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    # dask configures its loggers at import (INFO by default); the CLI decides what the user
    # sees, in this process and in the worker processes it starts
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", logging.getLevelName(max(level, logging.WARNING)).lower()
                          if args.verbose else "error")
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
