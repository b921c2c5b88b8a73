"""``python -m gridnoise.docs``: regenerate the figures of ``docs/figures/`` (see the package)."""

from __future__ import annotations

import argparse
import fnmatch
import shutil
import subprocess
import sys
import time
from pathlib import Path

from gridnoise.docs import (
    FIGURES,
    DocFigure,
    check_figures,
    figure_state,
    repository_root,
    save_doc_figure,
    select,
)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m gridnoise.docs",
        description="regenerate docs/figures/ from the shipped configs (gridnoise run, "
        "then gridnoise report); each figure carries its config's fingerprint, the digest "
        "of what it draws and its data, which --check draws again",
    )
    p.add_argument("--list", action="store_true", help="list the figures and their state")
    p.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if a figure is stale: drawn from another config, or drawn differently "
        "from what today's code draws from the data it carries (no sweep runs)",
    )
    p.add_argument(
        "--only", nargs="+", metavar="NAME", help="figures to regenerate (e.g. fig3 figS1-above)"
    )
    p.add_argument(
        "--work",
        default="build/docs",
        metavar="DIR",
        help="folder for the stores and reports (default: build/docs under the checkout); "
        "a finished store there is reused",
    )
    p.add_argument("--workers", type=int, default=None, help="local worker processes")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="recompute the stores in --work (after a change of the code that shapes results)",
    )
    return p


def _gridnoise(*args: str) -> int:
    """Run the ``gridnoise`` CLI as a user would (its output goes to ours)."""
    return subprocess.call([sys.executable, "-m", "gridnoise", *args])


def _regenerate(chosen: list[DocFigure], root: Path, work: Path, extra: list[str]) -> int:
    from gridnoise.figures import FigureRecipe
    from gridnoise.provenance import figure_metadata
    from gridnoise.report import write_report

    work.mkdir(parents=True, exist_ok=True)
    failed = []
    for config in dict.fromkeys(f.config for f in chosen):
        store, report = work / f"{config}.zarr", work / f"{config}-report"
        start = time.perf_counter()
        cfg = root / "configs" / f"{config}.yaml"
        if _gridnoise("run", str(cfg), "-o", str(store), "--no-progress", *extra) != 0:
            failed.append(f"{config}: gridnoise run failed")
            continue
        ran = time.perf_counter() - start  # the whole gridnoise run (0 jobs if resumed)
        if report.exists():
            shutil.rmtree(report)
        recipes: dict = {}
        errors: list[str] = []
        write_report(store, report, errors, recipes=recipes)
        if errors:
            failed += [f"{config}: gridnoise report: {e}" for e in errors]
            continue
        for fig in (f for f in chosen if f.config == config):
            hits = sorted(n for n in recipes if fnmatch.fnmatchcase(n, fig.report_file))
            if len(hits) != 1:
                failed.append(f"{fig.name}: {len(hits)} report figures match {fig.report_file}")
                continue
            t0 = time.perf_counter()
            recipe = FigureRecipe.of(recipes[hits[0]]).trimmed()
            path = root / "docs" / "figures" / fig.name
            size = save_doc_figure(recipe, path, figure_metadata(store, "png"))
            print(
                f"{fig.name} <- {cfg.relative_to(root)} (gridnoise run: {ran:.0f} s; "
                f"drawn with its data, {size / 1e3:.0f} kB, in {time.perf_counter() - t0:.0f} s)"
            )
    for line in failed:
        print(f"gridnoise.docs: {line}", file=sys.stderr)
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m gridnoise.docs``."""
    args = _parser().parse_args(argv)
    root = repository_root()
    if args.list:
        for fig in FIGURES:
            print(f"{Path(fig.name).stem:38s} {fig.paper:32s} configs/{fig.config}.yaml  ", end="")
            print(figure_state(fig, root))
        return 0
    if args.check:
        problems = check_figures(root)
        for line in problems:
            print(line)
        return 1 if problems else 0
    try:
        chosen = select(args.only)
    except ValueError as exc:
        print(f"gridnoise: error: {exc}", file=sys.stderr)
        return 2
    work = Path(args.work) if Path(args.work).is_absolute() else root / args.work
    extra = ["--workers", str(args.workers)] if args.workers else []
    extra += ["--overwrite"] if args.overwrite else []
    return _regenerate(chosen, root, work, extra)


if __name__ == "__main__":
    sys.exit(main())
