"""Figures and a Markdown summary of a sweep store (``gridnoise report STORE [-o DIR]``).

:func:`write_report` runs the analyses of :mod:`gridnoise.analysis` on a store of the
dataset contract and writes PNG figures (matplotlib's Agg canvas, no pyplot state) and
``summary.md``. A figure that makes no sense for a store — Berry–Esseen curves with one
number of sources, theory-against-simulation for a theory-only store — is skipped with a
note in the summary; a section that fails is noted, never fatal.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from gridnoise.analysis import agreement, berry_esseen, distance_decay, injected_cumulants
from gridnoise.analysis._common import config_of
from gridnoise.contract import JOB_DIMS, NODE

__all__ = ["build_report", "open_store", "write_report"]

logger = logging.getLogger(__name__)

_SYMBOL = {"skewness": "skewness", "kurtosis": "excess kurtosis", "variance": "variance"}


def open_store(store_or_ds) -> xr.Dataset:
    """The dataset itself, or ``xarray.open_zarr`` of a store path (lazy, dask-backed),
    with the layout coordinates as variables (:func:`gridnoise.analysis.as_variables`)."""
    from gridnoise.analysis._common import as_variables

    if isinstance(store_or_ds, xr.Dataset):
        return as_variables(store_or_ds)
    return as_variables(xr.open_zarr(store_or_ds))


def _fmt(x, digits: int = 3) -> str:
    x = float(x)
    if np.isnan(x):
        return "—"
    if np.isinf(x):
        return "∞" if x > 0 else "−∞"
    return f"{x:.{digits}g}"


def _ci(lo, hi) -> str:
    return "—" if np.isnan(float(lo)) and np.isnan(float(hi)) else f"[{_fmt(lo)}, {_fmt(hi)}]"


def _slug(label) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(label)).strip("_") or "profile"


def _has_simulation(ds: xr.Dataset) -> bool:
    return "skewness" in ds and bool(ds["skewness"].notnull().any().compute())


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def _store_section(ds: xr.Dataset, a3, a4) -> list[str]:
    rows = [["grid", str(ds.attrs.get("grid", "—"))], ["seed", str(ds.attrs.get("seed", "—"))]]
    for dim in (*JOB_DIMS, NODE):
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
    rows.append(["injected noise", f"{_per_tau0(a3, 'a3')}, {_per_tau0(a4, 'a4')} "
                                   f"(from {a3.attrs['origin']})"])
    return ["## Store", ""] + _table(["", ""], rows) + [""]


def _per_tau0(a: xr.DataArray, name: str) -> str:
    """``a3 = -0.5``, or one value per tau0 where the injected noise differs by tau0."""
    if "tau0" in a.dims and a.sizes["tau0"] > 1:
        a = a.mean([d for d in a.dims if d != "tau0"]) if a.ndim > 1 else a
        if np.ptp(a.values) > 0:
            return ", ".join(f"{name} = {_fmt(v)} at tau0 = {_fmt(t)} s"
                             for t, v in zip(a.tau0.values, a.values, strict=True))
    return f"{name} = {_fmt(a.mean())}"


def _agreement_section(ag: xr.Dataset) -> list[str]:
    rows = []
    for stat in ag.statistic.values:
        for inertia in ag.inertia.values:
            for tau in ag.tau0.values:
                sel = ag.sel(statistic=stat, inertia=inertia, tau0=tau)
                rows.append(
                    [
                        str(inertia),
                        _fmt(tau),
                        str(stat),
                        _fmt(sel.fraction_within, 3),
                        str(int(sel.n_points)),
                        _fmt(sel.z_mean, 2),
                        _fmt(sel.z_rms, 2),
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
    ]
    return (
        [
            "## Agreement of simulation with theory",
            "",
            "z = (simulation − theory) / stderr per node; about 0.95 within 2σ means agreement.",
            "",
        ]
        + _table(head, rows)
        + [""]
    )


def _decay_section(decays: dict, m) -> list[str]:
    rows = []
    for (source, metric), dd in decays.items():
        units = "hops" if metric == "hops" else dd.decay_length.attrs.get("units") or "1/pu"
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
                            _fmt(tau),
                            f"{_fmt(s.decay_length)} {units}",
                            _ci(s.decay_length_ci_low, s.decay_length_ci_high),
                            _fmt(s.amplitude),
                            _fmt(s.offset),
                        ]
                    )
    head = ["source", "metric", "statistic", "inertia", "τ0 (s)", "decay length ℓ", "95 % CI",
            "A", "c"]
    return (
        [
            f"## Distance decay (M = {m})",
            "",
            "Fit of |x|(r)/|a_p| ≈ A exp(−r/ℓ) + c to the per-distance means; "
            "ℓ = ∞ means no decay, and a decay is only as large as its amplitude A against "
            "the far-field level c.",
            "",
        ]
        + _table(head, rows)
        + [""]
    )


def _slope_cell(be, source, stat, prefix="") -> str:
    s = be.sel(source=source, statistic=stat)
    ci = _ci(s[prefix + "slope_ci_low"], s[prefix + "slope_ci_high"])
    return f"{_fmt(s[prefix + 'slope'])} {ci}"


def _participation_source(be: xr.Dataset) -> str:
    tau = float(be.attrs.get("participation_tau0", np.nan))
    if np.isnan(tau):
        return "stored: (Σ_s G1²)²/Σ_s G1⁴ from the long-τ0 Green's functions"
    return f"a4 / theory kurtosis at τ0 = {_fmt(tau)} s"


def _berry_esseen_section(bes: dict[str, xr.Dataset]) -> list[str]:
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
                            _fmt(tau),
                            _slope_cell(b, "simulation", stat),
                            _slope_cell(b, "theory", stat),
                            _slope_cell(b, "simulation", stat, "participation_"),
                            _slope_cell(b, "theory", stat, "participation_"),
                            _fmt(be.reference_slope.sel(statistic=stat)),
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
            + ("the median over the nodes of each placement, averaged over placements "
               "(in P bins: the median)" if be.attrs.get("average") == "median"
               else "the mean over nodes and placements")
            + ". Over a modest range of M the slopes in M are pre-asymptotic; "
            "the asymptotic rates apply in P.",
            "",
        ]
        + _table(head, rows)
        + [""]
    )


def _node_values(ds, stat, inertia, m, scale, theory=False):
    name = f"theory_{stat}" if theory else stat
    order = ("tau0", "placement", "node")
    x = abs(ds[name].sel(inertia=inertia, n_sources=m)).transpose(*order)
    err = None
    if not theory and f"{stat}_stderr" in ds:
        err = ds[f"{stat}_stderr"].sel(inertia=inertia, n_sources=m).transpose(*order)
    x, err = (x / scale, None if err is None else err / scale) if scale is not None else (x, err)
    return x.compute(), None if err is None else err.compute()


def _decay_figure(ds, dd_sim, dd_theory, inertia, m, scales, has_sim) -> Figure:
    stats = list(dd_theory.statistic.values)
    taus = dd_theory.tau0.values
    fig = Figure(figsize=(3.4 * len(taus), 3.0 * len(stats)), layout="constrained")
    axes = fig.subplots(len(stats), len(taus), squeeze=False)
    r = ds.distance.sel(n_sources=m).transpose("placement", "node").compute()
    for i, stat in enumerate(stats):
        th, _ = _node_values(ds, stat, inertia, m, scales.get(stat), theory=True)
        sim, err = _node_values(ds, stat, inertia, m, scales.get(stat)) if has_sim else (None, None)
        for j, tau in enumerate(taus):
            ax = axes[i, j]
            rr = r.values.ravel()
            jitter = 0.08 * np.random.default_rng(0).standard_normal(rr.size)
            if sim is not None:
                ax.errorbar(
                    rr + jitter,
                    sim.sel(tau0=tau).values.ravel(),
                    yerr=None if err is None else err.sel(tau0=tau).values.ravel(),
                    fmt=".",
                    ms=3,
                    alpha=0.5,
                    color="C0",
                    label="simulation (nodes)",
                )
            ax.plot(
                rr - jitter,
                th.sel(tau0=tau).values.ravel(),
                "x",
                ms=3,
                color="C1",
                alpha=0.6,
                label="theory (nodes)",
            )
            for dd, color, label in ((dd_sim, "C0", "simulation"), (dd_theory, "C1", "theory")):
                if dd is None:
                    continue
                c = dd.sel(statistic=stat, inertia=inertia, tau0=tau, n_sources=m)
                fit_r = (
                    np.linspace(0, float(np.nanmax(c.distance_mean)), 100)
                    if np.isfinite(c.distance_mean).any()
                    else []
                )
                ell = float(c.decay_length)
                if np.isfinite(float(c.amplitude)):
                    k = 0.0 if not np.isfinite(ell) or ell == 0 else 1.0 / ell
                    ax.plot(
                        fit_r,
                        float(c.amplitude) * np.exp(-k * np.asarray(fit_r)) + float(c.offset),
                        "-",
                        color=color,
                        lw=1.5,
                        label=f"{label} fit, ℓ = {_fmt(ell, 2)}",
                    )
            norm = f" / |a{3 if stat == 'skewness' else 4}|" if stat in scales else ""
            ax.set_title(f"τ0 = {_fmt(tau)} s")
            ax.set_xlabel("hops to the nearest source")
            ax.set_ylabel(f"|{_SYMBOL[stat]}|{norm} (1)")
            ax.legend(fontsize=6)
    fig.suptitle(f"Distance decay, M = {m}, inertia: {inertia}")
    return fig


def _log_axes(ax, xticks=None) -> None:
    """Log–log axes labelled with plain numbers at 1, 2, 5 × 10^k (or at `xticks`)."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(NullFormatter())
    if xticks is not None:
        ax.set_xticks(xticks)


def _berry_esseen_figure(be, inertia) -> Figure:
    fig = Figure(figsize=(9.0, 7.0), layout="constrained")
    axes = fig.subplots(2, 2, squeeze=False)
    m = be.n_sources.values.astype(float)
    for j, stat in enumerate(be.statistic.values):
        ref = float(be.reference_slope.sel(statistic=stat))
        for row, (xname, yname, xlabel) in enumerate(
            (
                ("n_sources", "value", "number of sources M (1)"),
                ("participation", "participation_value", "participation number P (1)"),
            )
        ):
            ax = axes[row, j]
            prefix = "" if row == 0 else "participation_"
            for k, tau in enumerate(be.tau0.values):
                for source, style in (("simulation", "o"), ("theory", "--")):
                    b = be.sel(source=source, statistic=stat, inertia=inertia, tau0=tau)
                    x = m if row == 0 else b[xname].values
                    y = b[yname].values
                    if not np.isfinite(y).any():
                        continue
                    slope = float(b[prefix + "slope"])
                    label = f"{source}, τ0 = {_fmt(tau)} s, slope {_fmt(slope, 2)}"
                    if source == "simulation":
                        err = b["stderr" if row == 0 else "participation_stderr"].values
                        ax.errorbar(x, y, yerr=err, fmt=style, ms=4, color=f"C{k}", label=label)
                    else:
                        ax.plot(x, y, style, color=f"C{k}", label=label)
            xs = m if row == 0 else be[xname].sel(inertia=inertia).values.ravel()
            xs = xs[np.isfinite(xs) & (xs > 0)]
            if xs.size:
                x0, x1 = xs.min(), xs.max()
                y0 = np.nanmax(be[yname].sel(statistic=stat, inertia=inertia).values)
                if np.isfinite(y0) and y0 > 0:
                    ax.plot(
                        [x0, x1],
                        [y0, y0 * (x1 / x0) ** ref],
                        ":",
                        color="k",
                        label=f"slope {ref:g}",
                    )
            _log_axes(ax, m if row == 0 else None)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(f"|{_SYMBOL[stat]}| (1)")
            ax.legend(fontsize=6)
    fig.suptitle(f"Berry–Esseen convergence, inertia: {inertia}")
    return fig


def _scatter_figure(ds, m) -> Figure:
    stats = [s for s in ("variance", "skewness", "kurtosis") if s in ds and f"theory_{s}" in ds]
    fig = Figure(figsize=(4.0 * len(stats), 3.8), layout="constrained")
    axes = fig.subplots(1, len(stats), squeeze=False)[0]
    markers = "os^vD"
    for ax, stat in zip(axes, stats, strict=True):
        sub = ds[[stat, f"theory_{stat}"] + ([f"{stat}_stderr"] if f"{stat}_stderr" in ds else [])]
        sub = sub.sel(n_sources=m).compute()
        for k, inertia in enumerate(sub.inertia.values):
            for c, tau in enumerate(sub.tau0.values):
                s = sub.sel(inertia=inertia, tau0=tau)
                x, y = s[f"theory_{stat}"].values.ravel(), s[stat].values.ravel()
                yerr = (
                    s[f"{stat}_stderr"].values.ravel()
                    if f"{stat}_stderr" in s and x.size <= 2000
                    else None
                )
                ax.errorbar(
                    x,
                    y,
                    yerr=yerr,
                    fmt=markers[k % len(markers)],
                    ms=3,
                    alpha=0.6,
                    color=f"C{c}",
                    label=f"{inertia}, τ0 = {_fmt(tau)} s",
                )
        both = np.concatenate([sub[f"theory_{stat}"].values.ravel(), sub[stat].values.ravel()])
        both = both[np.isfinite(both)]
        if both.size:
            lo, hi = both.min(), both.max()
            ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="simulation = theory")
            if stat == "variance" and lo > 0:
                ax.set_xscale("log")
                ax.set_yscale("log")
        units = ds[stat].attrs.get("units", "1")
        ax.set_xlabel(f"theory {_SYMBOL[stat]} ({units})")
        ax.set_ylabel(f"simulated {_SYMBOL[stat]} ({units})")
        ax.legend(fontsize=6)
    fig.suptitle(f"Theory against simulation per node, M = {m}")
    return fig


def build_report(store_or_ds, failures: list[str] | None = None) -> tuple[dict[str, Figure], str]:
    """The report's figures and Markdown summary, without writing anything.

    Parameters
    ----------
    store_or_ds : str, os.PathLike or xarray.Dataset
        A Zarr store of the dataset contract or the dataset.
    failures : list, optional
        Receives one ``"<section> failed: <error>"`` line per section or figure that
        raised (each is also noted in the summary; the rest of the report goes on).

    Returns
    -------
    figures : dict of str to matplotlib.figure.Figure
        By file name (see :func:`write_report`).
    summary : str
        Markdown text of ``summary.md``, linking the figures by file name.
    """
    ds = open_store(store_or_ds)
    if "max_rocof" in ds:
        return _disturbance_report(ds)
    a3, a4 = injected_cumulants(ds)
    has_sim = _has_simulation(ds)
    m = int(ds.n_sources.min())
    figures: dict[str, Figure] = {}
    notes: list[str] = []
    sections = _store_section(ds, a3, a4)

    def attempt(what, fn):
        try:
            return fn()
        except Exception as err:  # a report section never kills the report
            note = f"{what} failed: {type(err).__name__}: {err}"
            logger.error("report: %s", note)
            logger.debug("report: %s failed", what, exc_info=True)
            notes.append(note)
            if failures is not None:
                failures.append(note)
            return None

    def figure(name, what, fn):
        fig = attempt(what, fn)
        if fig is not None:
            figures[name] = fig

    if has_sim:
        ag = attempt("agreement", lambda: agreement(ds).drop_vars("z").compute())
        if ag is not None:
            sections += _agreement_section(ag)
    else:
        notes.append(
            "theory-only store (no simulated values): agreement and theory-vs-simulation skipped"
        )

    decays = {}
    for source in ("simulation", "theory") if has_sim else ("theory",):
        for metric in ("hops", "resistance") if "resistance_distance" in ds else ("hops",):
            dd = attempt(
                f"distance decay ({source}, {metric})",
                lambda s=source, mt=metric: distance_decay(ds, source=s, metric=mt),
            )
            if dd is not None:
                decays[(source, metric)] = dd
    if decays:
        sections += _decay_section(decays, m)
    scales = {}
    for stat, a in (("skewness", a3), ("kurtosis", a4)):
        if bool(np.all(np.isfinite(a))) and bool(np.all(a != 0)):
            scales[stat] = abs(a)
    if ("theory", "hops") in decays:
        for inertia in ds.inertia.values:
            figure(
                f"distance_decay_{_slug(inertia)}.png",
                f"distance-decay figure ({inertia})",
                lambda i=inertia: _decay_figure(
                    ds,
                    decays.get(("simulation", "hops")),
                    decays[("theory", "hops")],
                    i,
                    m,
                    scales,
                    has_sim,
                ),
            )

    if ds.sizes.get("n_sources", 0) < 2:
        notes.append("one number of sources only: Berry–Esseen analysis skipped")
    else:
        be = attempt("Berry–Esseen analysis", lambda: berry_esseen(ds))
        if be is not None:
            bes = {"all": be}
            for cls in ("source", "nonsource"):
                b = attempt(f"Berry–Esseen analysis ({cls} nodes)",
                            lambda c=cls: berry_esseen(ds, node_class=c))
                if b is not None:
                    bes[cls] = b
            sections += _berry_esseen_section(bes)
            for inertia in ds.inertia.values:
                figure(
                    f"berry_esseen_{_slug(inertia)}.png",
                    f"Berry–Esseen figure ({inertia})",
                    lambda i=inertia: _berry_esseen_figure(be, i),
                )

    if has_sim:
        figure(
            "theory_vs_simulation.png",
            "theory-vs-simulation figure",
            lambda: _scatter_figure(ds, m),
        )

    from gridnoise.figures import extra_figures

    for file_name, what, thunk in extra_figures(ds):
        figure(file_name, f"{what} figure", thunk)

    name = ds.attrs.get("name") or _name_from_config(ds) or "store"
    lines = [f"# gridnoise report: {name}", ""] + sections
    if figures:
        lines += ["## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in figures] + [""]
    if notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    return figures, "\n".join(lines)


def _disturbance_report(ds: xr.Dataset) -> tuple[dict[str, Figure], str]:
    """Figures and summary of a disturbance store (paper Fig. 1)."""
    from gridnoise.figures import disturbance_figures

    ds = ds.load()
    figures, sections = disturbance_figures(ds)
    rows = [["grid", str(ds.attrs.get("grid", "—"))],
            ["inertia", ", ".join(str(v) for v in ds.inertia.values)],
            ["windows (s after the step)", ", ".join(_fmt(w) for w in ds.window.values)]]
    if "done" in ds:
        rows.append(["jobs", f"{int(ds.done.size)} total, {int(ds.done.sum())} done, "
                             f"{int(ds.failed.sum()) if 'failed' in ds else 0} failed"])
    name = _name_from_config(ds) or "store"
    lines = [f"# gridnoise report: {name}", "", "## Store", ""] + _table(["", ""], rows) + [""]
    lines += sections + ["## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in figures] + [""]
    return figures, "\n".join(lines)


def write_report(store_or_ds, out_dir="report", failures: list[str] | None = None) -> list[Path]:
    """Write the report of a sweep store: PNG figures and ``summary.md``.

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

    Returns
    -------
    list of pathlib.Path
        The files written: ``distance_decay_<inertia>.png`` (per-node |skewness| and
        |kurtosis| against hops for each τ0 at the smallest M, simulation with error bars
        and theory, with fitted decays), ``berry_esseen_<inertia>.png`` (log–log against M
        and against the participation number, with the −1/2 and −1 reference slopes),
        ``theory_vs_simulation.png`` (like the paper's Fig. S1), the paper figures the
        store supports (:func:`gridnoise.figures.extra_figures`: ``node_panels_*``,
        ``angle_distributions_*``, ``green_ratios``, ``noise_series``; for a disturbance
        store ``rocof_maps_<inertia>.png`` and ``arrival_time.png`` instead of all the
        above) and, last,
        ``summary.md`` (axes, job counts, agreement fractions, decay lengths with
        intervals, Berry–Esseen slopes, notes on what was skipped).
    """
    figures, summary = build_report(store_or_ds, failures)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fig in figures.items():
        FigureCanvasAgg(fig)
        fig.savefig(out / name, dpi=110)
        written.append(out / name)
    path = out / "summary.md"
    path.write_text(summary, encoding="utf-8")
    logger.info("report: wrote %d figures and %s", len(written), path)
    return written + [path]


def _name_from_config(ds: xr.Dataset) -> str | None:
    name = config_of(ds).get("name")
    return str(name) if name else None
