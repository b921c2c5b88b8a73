"""The figures in ``docs/figures/``: which config draws each, and one command to redraw them.

``python -m gridnoise.docs`` runs each shipped config of :data:`FIGURES` into a store under
a work folder (``gridnoise run``; a finished store there is resumed, not recomputed),
writes its report (:func:`gridnoise.report.write_report`) and draws the report's figure to
``docs/figures/<name>``. Every figure carries the fingerprint of the config that made it,
the gridnoise version, the digest of what it draws (:func:`gridnoise.figures.figure_digest`:
its artists' data and style) and the data it was drawn from
(:class:`gridnoise.recipes.FigureRecipe`: the figure function and its arguments, trimmed
to the variables it draws; see :mod:`gridnoise.provenance`). :func:`check_figures` lists
the committed figures whose fingerprint no longer matches their config, or that today's
figure code, given the data they carry, draws differently (another style, another
layout, other labels): no sweep runs. The test suite runs it, so neither a changed config
nor a changed figure style can leave a stale picture in the documentation.

    python -m gridnoise.docs --list              # the table, with each figure's state
    python -m gridnoise.docs --only fig3 figS2   # regenerate some (names or configs)
    python -m gridnoise.docs                     # regenerate all
    python -m gridnoise.docs --check             # exit 1 if any figure is stale
    python -m gridnoise.docs --overwrite         # recompute the stores (code changed)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "FIGURES",
    "DocFigure",
    "check_figures",
    "config_fingerprint",
    "drawn_state",
    "figure_state",
    "repository_root",
    "save_doc_figure",
    "select",
]


@dataclass(frozen=True)
class DocFigure:
    """One figure of ``docs/figures/``.

    Attributes
    ----------
    name : str
        File name in ``docs/figures/``.
    config : str
        The config that draws it, ``configs/<config>.yaml``.
    report_file : str
        The report's file to copy (a glob pattern, matching exactly one file).
    paper : str
        The paper figure it reproduces.
    """

    name: str
    config: str
    report_file: str
    paper: str


#: Every figure in ``docs/figures/``, by the paper figure it reproduces.
FIGURES: tuple[DocFigure, ...] = (
    DocFigure("fig1-small-rocof-maps.png", "fig1-small", "rocof_maps_realistic*.png", "Fig. 1"),
    DocFigure(
        "fig1-small-rocof-maps-homogeneous.png",
        "fig1-small",
        "rocof_maps_homogeneous*.png",
        "Fig. 1 (homogeneous beside it)",
    ),
    DocFigure("fig3-small-node-panels.png", "fig3-small", "node_panels_*.png", "Fig. 3"),
    DocFigure("fig3-node-panels.png", "fig3", "node_panels_*.png", "Fig. 3 (full size)"),
    DocFigure(
        "fig4-small-angle-distributions.png", "fig4-small", "angle_distributions_*.png", "Fig. 4"
    ),
    DocFigure(
        "fig5-small-angle-distributions.png", "fig5-small", "angle_distributions_*.png", "Fig. 5"
    ),
    DocFigure(
        "fig6-small-angle-distributions.png", "fig6-small", "angle_distributions_*.png", "Fig. 6"
    ),
    DocFigure("figG-small-green-ratios.png", "figG-small", "green_ratios.png", "Fig. G"),
    DocFigure(
        "figS1-inside-theory-vs-simulation.png",
        "figS1-inside",
        "theory_vs_simulation.png",
        "Fig. S1 (inside the spectrum)",
    ),
    DocFigure(
        "figS1-above-theory-vs-simulation.png",
        "figS1-above",
        "theory_vs_simulation.png",
        "Fig. S1 (above the spectrum)",
    ),
    DocFigure("figS2-noise-series.png", "figS2", "noise_series.png", "Fig. S2"),
    DocFigure(
        "berry-esseen-small-slopes.png",
        "berry-esseen-small",
        "berry_esseen_*.png",
        "Sec. III E (Berry–Esseen)",
    ),
    DocFigure(
        "correlated-sources-small-berry-esseen.png",
        "correlated-sources-small",
        "berry_esseen_correlated_*.png",
        "Sec. III E under correlated sources",
    ),
    DocFigure(
        "renewables-berry-esseen-droop.png",
        "renewables",
        "berry_esseen_realistic.png",
        "sources at renewable buses, primary control",
    ),
    DocFigure(
        "renewables-berry-esseen-no-droop.png",
        "renewables",
        "berry_esseen_no-droop.png",
        "sources at renewable buses, no primary control",
    ),
)


def repository_root() -> Path:
    """The checkout holding ``configs/`` and ``docs/figures/`` (the package's parent)."""
    return Path(__file__).resolve().parents[2]


def config_fingerprint(config: str, root: str | os.PathLike | None = None) -> str:
    """:func:`gridnoise.jobs.fingerprint` of ``configs/<config>.yaml`` as it is now.

    Parses the file only (no grid is loaded).
    """
    from gridnoise.jobs import fingerprint
    from gridnoise.overrides import load_effective

    root = Path(root) if root is not None else repository_root()
    cfg, _ = load_effective(root / "configs" / f"{config}.yaml", ())
    return fingerprint(cfg)


def figure_state(fig: DocFigure, root: str | os.PathLike | None = None) -> str:
    """``"fresh"``, or what is wrong: ``"missing"``, ``"no metadata"``, ``"stale (...)"``.

    A figure is fresh when it was drawn from its config as it is now (the fingerprint)
    and when the figure function of today, given the data the file carries, draws what
    the file's digest says it drew (:func:`drawn_state`): no sweep runs.
    """
    from gridnoise.provenance import FINGERPRINT, read_figure_metadata

    root = Path(root) if root is not None else repository_root()
    path = root / "docs" / "figures" / fig.name
    if not path.is_file():
        return "missing"
    meta = read_figure_metadata(path)
    stamped = meta.get(FINGERPRINT)
    if not stamped:
        return f"no metadata (no {FINGERPRINT})"
    now = config_fingerprint(fig.config, root)
    if stamped != now:
        return f"stale (drawn from {stamped}, configs/{fig.config}.yaml is now {now})"
    return drawn_state(meta)


def drawn_state(meta: dict[str, str]) -> str:
    """``"fresh"`` when today's code draws, from the data a figure file carries, what its
    digest says was drawn; else what is wrong (``"no digest ..."``, ``"stale (...)"``).

    Parameters
    ----------
    meta : dict
        :func:`gridnoise.provenance.read_figure_metadata` of the file.
    """
    from gridnoise.provenance import DATA, DIGEST
    from gridnoise.recipes import FigureRecipe

    if not meta.get(DIGEST) or not meta.get(DATA):
        missing = " and ".join(k for k in (DIGEST, DATA) if not meta.get(k))
        return f"no digest of what is drawn (no {missing}: drawn before they were stored)"
    try:
        recipe = FigureRecipe.decode(meta[DATA])
        now = recipe.digest()
    except Exception as err:  # the data no longer draws: as stale as a changed style
        return f"stale (its data no longer draws: {type(err).__name__}: {err})"
    if now is None:
        return f"stale (its data no longer draws a figure: {recipe.function} drew none)"
    if now != meta[DIGEST]:
        return (
            f"stale (drawn differently: {recipe.function} now draws digest {str(now)[:16]} "
            f"from the data the file carries, the file was drawn as {meta[DIGEST][:16]})"
        )
    return "fresh"


def check_figures(root: str | os.PathLike | None = None) -> list[str]:
    """One line per problem with ``docs/figures/``; empty when every figure is fresh.

    Problems: a figure of :data:`FIGURES` without the fingerprint or drawn from another
    version of its config, without the digest and data of what it draws, or drawn
    differently from what today's code draws from its data; a figure file in
    ``docs/figures/`` not in the table. A figure
    of the table not yet drawn is no problem here (``--list`` shows it as ``missing``).
    """
    root = Path(root) if root is not None else repository_root()
    problems = []
    for fig in FIGURES:
        state = figure_state(fig, root)
        if state not in ("fresh", "missing"):
            problems.append(f"docs/figures/{fig.name}: {state}")
    known = {f.name for f in FIGURES}
    for path in sorted((root / "docs" / "figures").glob("*")):
        if path.suffix.lower() in (".png", ".pdf", ".svg") and path.name not in known:
            problems.append(f"docs/figures/{path.name}: not in gridnoise.docs.FIGURES")
    return problems


def save_doc_figure(recipe, path: str | os.PathLike, metadata: dict[str, str]) -> int:
    """Draw ``recipe`` to the PNG file ``path`` carrying its digest and data.

    Parameters
    ----------
    recipe : gridnoise.recipes.FigureRecipe
        The figure function and its data (trimmed, :meth:`FigureRecipe.trimmed`).
    path : str or os.PathLike
        The PNG file written.
    metadata : dict
        :func:`gridnoise.provenance.figure_metadata` of the store (``png``); the digest
        (:data:`~gridnoise.provenance.DIGEST`) and the data
        (:data:`~gridnoise.provenance.DATA`) are added.

    Returns
    -------
    int
        The file's size (bytes).

    Raises
    ------
    RuntimeError
        If the figure drawn from the stored text differs from the recipe's (data that do
        not survive the round trip): ``--check`` would call it stale.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from gridnoise.figures import figure_digest
    from gridnoise.provenance import DATA, DIGEST
    from gridnoise.recipes import FigureRecipe, drawing_style
    from gridnoise.report import DEFAULT_DPI

    data = recipe.encode()
    with drawing_style():
        fig = FigureRecipe.decode(data).draw()
        if fig is None:
            raise RuntimeError(f"{Path(path).name}: the stored data draw no figure")
        digest = figure_digest(fig)
        if digest != recipe.digest():
            raise RuntimeError(f"{Path(path).name}: the stored data draw another figure")
        FigureCanvasAgg(fig)
        meta = {**metadata, DIGEST: digest, DATA: data}
        fig.savefig(path, format="png", dpi=DEFAULT_DPI, metadata=meta)
    return Path(path).stat().st_size


def select(names: list[str] | None) -> list[DocFigure]:
    """The figures named (a file name, its stem, a prefix such as ``fig3``, or a config).

    Raises
    ------
    ValueError
        For a name that matches no figure, listing the names.
    """
    if not names:
        return list(FIGURES)
    chosen: list[DocFigure] = []
    for name in names:
        hits = [
            f
            for f in FIGURES
            if name in (f.name, Path(f.name).stem, f.config) or f.name.startswith(name + "-")
        ]
        if not hits:
            raise ValueError(
                f"--only: no figure {name!r}; figures: "
                + ", ".join(Path(f.name).stem for f in FIGURES)
            )
        chosen += [f for f in hits if f not in chosen]
    return chosen
