"""The Markdown summary of a sweep store and its figures (``gridnoise report STORE [-o DIR]``).

:func:`write_report` runs the analyses of :mod:`gridnoise.analysis` on a store of the
dataset contract, draws the figures of :mod:`gridnoise.figures` (matplotlib's Agg canvas,
no pyplot state) and writes them as PNG (default, :data:`DEFAULT_DPI`), PDF or SVG files
(``--format``, ``--dpi``) with ``summary.md``, in the style of
:data:`gridnoise.figures.FIGURE_STYLE`. The summary is the
sections of :data:`_SECTIONS` in order, each a function of the report being built that
returns its Markdown lines and adds its figures and notes. A figure that makes no sense
for a store — Berry–Esseen curves with one number of sources, theory-against-simulation
for a theory-only store — is skipped with a note in the summary; a section that fails is
noted, never fatal.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from gridnoise.analysis import (
    agreement,
    as_variables,
    berry_esseen,
    config_of,
    distance_decay,
    injected_cumulants,
)
from gridnoise.contract import JOB_DIMS, NODE
from gridnoise.figures import (
    FIGURE_STYLE,
    berry_esseen_figure,
    correlated_berry_esseen_figure,
    correlated_berry_esseen_table,
    distance_decay_figure,
    disturbance_figures,
    disturbance_recipes,
    extra_figures,
    fmt,
    slug,
    table,
    theory_vs_simulation_figure,
)
from gridnoise.marks import MARK, agreement_flag, fit_flag, noise_section
from gridnoise.provenance import figure_metadata

__all__ = ["DEFAULT_DPI", "FORMATS", "build_report", "write_report"]

logger = logging.getLogger(__name__)


def _analysis_dataset(store_or_ds) -> xr.Dataset:
    """The dataset itself, or ``xarray.open_zarr`` of a store path (lazy, dask-backed),
    with the layout coordinates as variables (:func:`gridnoise.analysis.as_variables`)."""
    if isinstance(store_or_ds, xr.Dataset):
        return as_variables(store_or_ds)
    return as_variables(xr.open_zarr(store_or_ds))


@dataclass
class _Report:
    """A noise store's report while its sections are built: figures and notes so far."""

    ds: xr.Dataset
    failures: list[str] | None
    a3: xr.DataArray
    a4: xr.DataArray
    has_sim: bool
    m: int  # the smallest number of sources
    figures: dict[str, Figure] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: The whole store where it has a ``correlation`` axis (``ds`` is then its least ρ).
    full: xr.Dataset | None = None
    #: Receives ``{file name: thunk}`` of every figure drawn, where asked for.
    recipes: dict[str, Callable[[], Figure | None]] | None = None

    @classmethod
    def of(cls, ds: xr.Dataset, failures: list[str] | None) -> _Report:
        a3, a4 = injected_cumulants(ds)
        full = None
        if "correlation" in ds.dims:  # Berry–Esseen reads every ρ, the rest the least
            full, rho = ds, float(ds.correlation.min())
            ds = ds.sel(correlation=rho)
        has_sim = "skewness" in ds and bool(ds["skewness"].notnull().any().compute())
        report = cls(ds, failures, a3, a4, has_sim, int(ds.n_sources.min()), full=full)
        if full is not None:
            report.notes.append(
                f"correlation axis: sections other than the correlated Berry–Esseen one "
                f"describe correlation = {rho:g}"
            )
        return report

    def attempt(self, what: str, fn: Callable[[], Any]) -> Any:
        """``fn()``, or None with a note (and a failure) if it raises."""
        try:
            return fn()
        except Exception as err:  # a report section never kills the report
            note = f"{what} failed: {type(err).__name__}: {err}"
            logger.error("report: %s", note)
            logger.debug("report: %s failed", what, exc_info=True)
            self.notes.append(note)
            if self.failures is not None:
                self.failures.append(note)
            return None

    def figure(self, name: str, what: str, fn: Callable[[], Figure | None]) -> None:
        """Add the figure ``fn()`` as file ``name``, or a note if drawing it fails or
        there is nothing to draw (``fn()`` is None: no empty figure is written)."""
        failed = len(self.notes)
        fig = self.attempt(what, fn)
        if fig is not None:
            self.figures[name] = fig
            if self.recipes is not None:
                self.recipes[name] = fn
        elif len(self.notes) == failed:
            logger.warning("report: %s skipped: no data to draw", what)
            self.notes.append(f"{what}: skipped, no data to draw")


# ---------------------------------------------------------------------- the sections


def _store_section(r: _Report) -> list[str]:
    return _store_table(r.ds if r.full is None else r.full, r.a3, r.a4)


def _noise_section(r: _Report) -> list[str]:
    return noise_section(r.ds, r.a3, r.a4)  # realised against target, marked (gridnoise.marks)


def _agreement_section(r: _Report) -> list[str]:
    if not r.has_sim:
        r.notes.append(
            "theory-only store (no simulated values): agreement and theory-vs-simulation skipped"
        )
        return []
    ag = r.attempt("agreement", lambda: agreement(r.ds).drop_vars("z").compute())
    return [] if ag is None else _agreement_table(ag)


def _decay_section(r: _Report) -> list[str]:
    """Decay lengths by source and metric, and a distance-decay figure per inertia."""
    decays = {}
    for source in ("simulation", "theory") if r.has_sim else ("theory",):
        for metric in ("hops", "resistance") if "resistance_distance" in r.ds else ("hops",):
            dd = r.attempt(
                f"distance decay ({source}, {metric})",
                lambda s=source, mt=metric: distance_decay(r.ds, source=s, metric=mt),
            )
            if dd is not None:
                decays[(source, metric)] = dd
    if ("theory", "hops") in decays:
        scales = _scales(r)
        for inertia in r.ds.inertia.values:
            r.figure(
                f"distance_decay_{slug(inertia)}.png",
                f"distance-decay figure ({inertia})",
                partial(
                    distance_decay_figure,
                    r.ds,
                    decays.get(("simulation", "hops")),
                    decays[("theory", "hops")],
                    inertia,
                    r.m,
                    scales,
                    r.has_sim,
                ),
            )
    return _decay_table(decays, r.m) if decays else []


def _scales(r: _Report) -> dict[str, xr.DataArray]:
    """|a3|, |a4| dividing the skewness and kurtosis where the injected values are known."""
    scales = {}
    for stat, a in (("skewness", r.a3), ("kurtosis", r.a4)):
        if bool(np.all(np.isfinite(a))) and bool(np.all(a != 0)):
            scales[stat] = abs(a)
    return scales


def _berry_esseen_section(r: _Report) -> list[str]:
    """Slopes in M and in P for all nodes, the sources and the rest; a figure per inertia."""
    if r.ds.sizes.get("n_sources", 0) < 2:
        r.notes.append("one number of sources only: Berry–Esseen analysis skipped")
        return []
    ds = r.ds if r.full is None else r.full
    be = r.attempt("Berry–Esseen analysis", lambda: berry_esseen(ds))
    if be is None:
        return []
    bes = {"all": be}
    for cls in ("source", "nonsource"):
        b = r.attempt(
            f"Berry–Esseen analysis ({cls} nodes)", lambda c=cls: berry_esseen(ds, node_class=c)
        )
        if b is not None:
            bes[cls] = b
    correlated = []
    if "correlation" in be.dims:  # the plain figure and table for the least correlation
        for inertia in r.ds.inertia.values:
            r.figure(
                f"berry_esseen_correlated_{slug(inertia)}.png",
                f"correlated Berry–Esseen figure ({inertia})",
                partial(correlated_berry_esseen_figure, be, inertia),
            )
        correlated = correlated_berry_esseen_table(be)
        rho = float(be.correlation.min())
        bes = {k: b.sel(correlation=rho) for k, b in bes.items()}
        be = bes["all"]
    for inertia in r.ds.inertia.values:
        r.figure(
            f"berry_esseen_{slug(inertia)}.png",
            f"Berry–Esseen figure ({inertia})",
            partial(berry_esseen_figure, be, inertia),
        )
    return _berry_esseen_table(bes) + correlated


def _figures_section(r: _Report) -> list[str]:
    """Theory against simulation, and the paper figures the store supports (no text)."""
    if r.has_sim:
        r.figure(
            "theory_vs_simulation.png",
            "theory-vs-simulation figure",
            partial(theory_vs_simulation_figure, r.ds, r.m),
        )
    for file_name, what, thunk in extra_figures(r.ds):
        r.figure(file_name, f"{what} figure", thunk)
    return []


#: The summary's sections, in order (each may add figures and notes to the report).
_SECTIONS: tuple[Callable[[_Report], list[str]], ...] = (
    _store_section,
    _noise_section,
    _agreement_section,
    _decay_section,
    _berry_esseen_section,
    _figures_section,
)


def build_report(
    store_or_ds, failures: list[str] | None = None, recipes: dict | None = None
) -> tuple[dict[str, Figure], str]:
    """The report's figures and Markdown summary, without writing anything.

    Parameters
    ----------
    store_or_ds : str, os.PathLike or xarray.Dataset
        A Zarr store of the dataset contract or the dataset.
    failures : list, optional
        Receives one ``"<section> failed: <error>"`` line per section or figure that
        raised (each is also noted in the summary; the rest of the report goes on).
    recipes : dict, optional
        Receives ``{file name: thunk}`` for every figure: a ``functools.partial`` of a
        :mod:`gridnoise.figures` function (:meth:`gridnoise.recipes.FigureRecipe.of`),
        to draw the figure again from its data.

    Returns
    -------
    figures : dict of str to matplotlib.figure.Figure
        By file name (see :func:`write_report`).
    summary : str
        Markdown text of ``summary.md``, linking the figures by file name.
    """
    ds = _analysis_dataset(store_or_ds)
    if "max_rocof" in ds:
        return _disturbance_report(ds, recipes)
    report = _Report.of(ds, failures)
    report.recipes = recipes
    sections = [line for section in _SECTIONS for line in section(report)]
    name = ds.attrs.get("name") or _name_from_config(ds) or "store"
    lines = [f"# gridnoise report: {name}", ""] + sections
    if report.figures:
        lines += ["## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in report.figures] + [""]
    if report.notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in report.notes] + [""]
    return report.figures, "\n".join(lines)


# ---------------------------------------------------------------------- the tables


def _ci(lo, hi) -> str:
    return "—" if np.isnan(float(lo)) and np.isnan(float(hi)) else f"[{fmt(lo)}, {fmt(hi)}]"


def _store_table(ds: xr.Dataset, a3, a4) -> list[str]:
    rows = [["grid", str(ds.attrs.get("grid", "—"))], ["seed", str(ds.attrs.get("seed", "—"))]]
    for dim in (*JOB_DIMS, "correlation", NODE):  # correlation: only where configured
        if dim not in ds.coords:
            continue
        values = ds[dim].values
        units = ds[dim].attrs.get("units")
        label = f"{dim} ({units})" if units and units != "1" else dim
        shown = ", ".join(str(v) for v in values) if values.size <= 12 else f"{values.size} values"
        rows.append([label, shown])
    if "done" in ds:
        total = int(ds.done.size)
        done = int(ds.done.sum().compute())
        failed = int(ds.failed.sum().compute()) if "failed" in ds else 0
        rows.append(["jobs", f"{total} total, {done} done, {failed} failed"])
    rows.append(
        [
            "injected noise",
            f"{_per_tau0(a3, 'a3')}, {_per_tau0(a4, 'a4')} (from {a3.attrs['origin']})",
        ]
    )
    return ["## Store", ""] + table(["", ""], rows) + [""]


def _per_tau0(a: xr.DataArray, name: str) -> str:
    """``a3 = -0.5``, or one value per tau0 where the injected noise differs by tau0."""
    if "tau0" in a.dims and a.sizes["tau0"] > 1:
        a = a.mean([d for d in a.dims if d != "tau0"]) if a.ndim > 1 else a
        if np.ptp(a.values) > 0:
            return ", ".join(
                f"{name} = {fmt(v)} at tau0 = {fmt(t)} s"
                for t, v in zip(a.tau0.values, a.values, strict=True)
            )
    return f"{name} = {fmt(a.mean())}"


def _agreement_table(ag: xr.Dataset) -> list[str]:
    rows = []
    for stat in ag.statistic.values:
        for inertia in ag.inertia.values:
            for tau in ag.tau0.values:
                sel = ag.sel(statistic=stat, inertia=inertia, tau0=tau)
                rows.append(
                    [
                        str(inertia),
                        fmt(tau),
                        str(stat),
                        fmt(sel.fraction_within, 3),
                        str(int(sel.n_points)),
                        fmt(sel.z_mean, 2),
                        fmt(sel.z_rms, 2),
                        agreement_flag(sel.fraction_within),
                    ]
                )
    head = [
        "inertia",
        "τ0 (s)",
        "statistic",
        f"fraction |z| < {ag.attrs['threshold']:g}",
        "nodes",
        "mean z",
        "rms z",
        "flag",
    ]
    marked = [
        f"{MARK} below 0.9 of the nodes within 2σ: simulation and theory disagree, or one "
        "job's sample does. The nodes of a job share its realisations, so their z move "
        "together (most at long τ0, where the whole grid follows the noise): a row holds "
        "about as many independent checks as jobs, and a job whose noise realised a variance "
        "or a4 off the target (the realised-noise table) takes all its nodes along. A mean z "
        "within about ±2/√jobs of 0 says the row agrees within its sample.",
        "",
    ]
    return (
        [
            "## Agreement of simulation with theory",
            "",
            "z = (simulation − theory) / stderr per node; about 0.95 within 2σ means agreement.",
            "",
        ]
        + table(head, rows)
        + [""]
        + (marked if any(row[-1] for row in rows) else [])
    )


def _decay_table(decays: dict, m) -> list[str]:
    rows = []
    for (source, metric), dd in decays.items():
        units = "hops" if metric == "hops" else "pu"  # resistance distance: pu impedance
        for stat in dd.statistic.values:
            for inertia in dd.inertia.values:
                for tau in dd.tau0.values:
                    s = dd.sel(statistic=stat, inertia=inertia, tau0=tau, n_sources=m)
                    rows.append(
                        [
                            source,
                            metric,
                            str(stat),
                            str(inertia),
                            fmt(tau),
                            f"{fmt(s.decay_length)} {units}",
                            _ci(s.decay_length_ci_low, s.decay_length_ci_high),
                            fmt(s.amplitude),
                            fmt(s.offset),
                            fit_flag(s.decay_length, s.decay_length_ci_low, s.decay_length_ci_high),
                        ]
                    )
    head = [
        "source",
        "metric",
        "statistic",
        "inertia",
        "τ0 (s)",
        "decay length ℓ",
        "95 % CI",
        "A",
        "c",
        "flag",
    ]
    return (
        [
            f"## Distance decay (M = {m})",
            "",
            "Fit of |x|(r)/|a_p| ≈ A exp(−r/ℓ) + c to the per-distance means; "
            "ℓ = ∞ means no decay, and a decay is only as large as its amplitude A against "
            "the far-field level c.",
            "",
        ]
        + table(head, rows)
        + [""]
        + (
            [
                f"{MARK} not constrained: the interval is unbounded (ℓ = ∞: no decay found). "
                "Where the theory's row is not constrained either, there is no decay to find "
                "at that τ0 on this grid (the response is spread over it: the physics, not "
                "too few samples); compare each simulation row with its theory row.",
                "",
            ]
            if any(row[-1] for row in rows)
            else []
        )
    )


def _slope_cell(be, source, stat, prefix="") -> str:
    s = be.sel(source=source, statistic=stat)
    ci = _ci(s[prefix + "slope_ci_low"], s[prefix + "slope_ci_high"])
    flag = fit_flag(s[prefix + "slope"], s[prefix + "slope_ci_low"], s[prefix + "slope_ci_high"])
    return f"{fmt(s[prefix + 'slope'])} {ci} {flag}".rstrip()


def _participation_source(be: xr.Dataset) -> str:
    tau = float(be.attrs.get("participation_tau0", np.nan))
    if np.isnan(tau):
        return "stored: (Σ_s G1²)²/Σ_s G1⁴ from the long-τ0 Green's functions"
    return f"a4 / theory kurtosis at τ0 = {fmt(tau)} s"


def _berry_esseen_table(bes: dict[str, xr.Dataset]) -> list[str]:
    """Slope table: one row per statistic, node class, inertia and τ0."""
    rows = []
    be = bes["all"]
    for stat in be.statistic.values:
        for cls, b_cls in bes.items():
            for inertia in be.inertia.values:
                for tau in be.tau0.values:
                    b = b_cls.sel(inertia=inertia, tau0=tau)
                    rows.append(
                        [
                            str(stat),
                            cls,
                            str(inertia),
                            fmt(tau),
                            _slope_cell(b, "simulation", stat),
                            _slope_cell(b, "theory", stat),
                            _slope_cell(b, "simulation", stat, "participation_"),
                            _slope_cell(b, "theory", stat, "participation_"),
                            fmt(be.reference_slope.sel(statistic=stat)),
                        ]
                    )
    head = [
        "statistic",
        "nodes",
        "inertia",
        "τ0 (s)",
        "simulation slope in M",
        "theory slope in M",
        "simulation slope in P",
        "theory slope in P",
        "asymptotic",
    ]
    return (
        [
            "## Berry–Esseen slopes",
            "",
            "Log–log slopes of |skewness| and excess kurtosis against the number of sources M "
            "and against the participation number P "
            f"({_participation_source(be)}), with 95 % intervals; nodes: all, the sources, "
            "the other nodes, summarized by "
            + (
                "the median over the nodes of each placement, averaged over placements "
                "(in P bins: the median)"
                if be.attrs.get("average") == "median"
                else "the mean over nodes and placements"
            )
            + ". Over a modest range of M the slopes in M are pre-asymptotic; "
            "the asymptotic rates apply in P.",
            "",
        ]
        + table(head, rows)
        + [""]
    )


# ------------------------------------------------------------ disturbance stores


def _disturbance_report(ds: xr.Dataset, recipes: dict | None) -> tuple[dict[str, Figure], str]:
    """Figures and summary of a disturbance store (paper Fig. 1)."""
    ds = ds.load()
    figures, sections = disturbance_figures(ds)
    if recipes is not None:
        recipes.update(disturbance_recipes(ds))
    rows = [
        ["grid", str(ds.attrs.get("grid", "—"))],
        ["inertia", ", ".join(str(v) for v in ds.inertia.values)],
        ["windows (s after the step)", ", ".join(fmt(w) for w in ds.window.values)],
    ]
    if "done" in ds:
        rows.append(
            [
                "jobs",
                f"{int(ds.done.size)} total, {int(ds.done.sum())} done, "
                f"{int(ds.failed.sum()) if 'failed' in ds else 0} failed",
            ]
        )
    name = _name_from_config(ds) or "store"
    lines = [f"# gridnoise report: {name}", "", "## Store", ""] + table(["", ""], rows) + [""]
    lines += sections + ["## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in figures] + [""]
    return figures, "\n".join(lines)


#: Output formats of :func:`write_report` (``gridnoise report --format``): PNG is raster,
#: PDF and SVG are vector (text as text, lines as paths).
FORMATS = ("png", "pdf", "svg")
#: Default resolution of PNG figures (dots per inch).
DEFAULT_DPI = 200


def write_report(
    store_or_ds,
    out_dir="report",
    failures: list[str] | None = None,
    *,
    format: str = "png",
    dpi: float = DEFAULT_DPI,
    recipes: dict | None = None,
) -> list[Path]:
    """Write the report of a sweep store: figures and ``summary.md``.

    Parameters
    ----------
    store_or_ds : str, os.PathLike or xarray.Dataset
        A Zarr store of the dataset contract (opened with ``xarray.open_zarr``) or the
        dataset.
    out_dir : str or os.PathLike
        Output folder, created if missing.
    failures : list, optional
        Receives the sections and figures that failed (see :func:`build_report`);
        ``gridnoise report`` exits with code 1 if there are any.
    format : {"png", "pdf", "svg"}
        File format of the figures (:data:`FORMATS`); PDF and SVG are vector figures.
    dpi : float
        Resolution of PNG figures (dots per inch, > 0); in PDF and SVG it only sets the
        resolution of rasterised artists (none in the report's figures).
    recipes : dict, optional
        Receives the figures' thunks by file name (see :func:`build_report`).

    Returns
    -------
    list of pathlib.Path
        The files written: ``distance_decay_<inertia>.<format>`` (per-node |skewness| and
        |kurtosis| against hops for each τ0 at the smallest M, simulation with error bars
        and theory, with fitted decays), ``berry_esseen_<inertia>`` (log–log against M
        and against the participation number, with the −1/2 and −1 reference slopes;
        with a ``correlation`` axis, for its smallest ρ, and
        ``berry_esseen_correlated_<inertia>``: against M for every ρ with the
        predicted saturation levels),
        ``theory_vs_simulation`` (like the paper's Fig. S1), the paper figures the
        store supports (:func:`gridnoise.figures.extra_figures`: ``node_panels_*``,
        ``angle_distributions_*``, ``green_ratios``, ``noise_series``; for a disturbance
        store ``rocof_maps_<inertia>`` and ``arrival_time`` instead of all the
        above) and, last,
        ``summary.md`` (axes, job counts, agreement fractions, decay lengths with
        intervals, Berry–Esseen slopes, notes on what was skipped), linking the figures.

    Raises
    ------
    ValueError
        On an unknown ``format`` or a ``dpi`` that is not a positive number.
    """
    if format not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {format!r}")
    if not (isinstance(dpi, int | float) and np.isfinite(dpi) and dpi > 0):
        raise ValueError(f"dpi must be a positive number, got {dpi!r}")
    written = []
    # text sizes are fixed when the artists are made, font embedding when they are saved
    with rc_context(FIGURE_STYLE):
        figures, summary = build_report(store_or_ds, failures, recipes)
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        for name, fig in figures.items():
            path = out / Path(name).with_suffix(f".{format}").name
            _save(fig, path, format, dpi, figure_metadata(store_or_ds, format))
            summary = summary.replace(f"]({name})", f"]({path.name})")
            written.append(path)
    path = out / "summary.md"
    path.write_text(summary, encoding="utf-8")
    logger.info("report: wrote %d figures and %s", len(written), path)
    return written + [path]


def _save(fig: Figure, path: Path, format: str, dpi: float, metadata: dict) -> None:
    """One figure file (Agg canvas; no pyplot state), carrying the config's fingerprint and
    the version in its metadata (:mod:`gridnoise.provenance`)."""
    FigureCanvasAgg(fig)
    fig.savefig(path, format=format, dpi=dpi, metadata=metadata)


def _name_from_config(ds: xr.Dataset) -> str | None:
    name = config_of(ds).get("name")
    return str(name) if name else None
