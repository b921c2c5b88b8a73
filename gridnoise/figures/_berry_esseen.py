"""Berry–Esseen convergence: log–log cumulants against M and the participation number."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from matplotlib.figure import Figure

from ._common import (
    LEGEND_FONTSIZE,
    STATISTIC_NAMES,
    fmt,
    log_axes,
    outside_legend,
    table,
    tau_colours,
    tau_label,
)

__all__ = [
    "berry_esseen_figure",
    "correlated_berry_esseen_figure",
    "correlated_berry_esseen_table",
]


def berry_esseen_figure(be, inertia) -> Figure:
    """Log–log |skewness| and excess kurtosis against M and against the participation number.

    Parameters
    ----------
    be : xarray.Dataset
        :func:`gridnoise.analysis.berry_esseen` of a store (all nodes).
    inertia : str
        The inertia label drawn; the −1/2 and −1 reference slopes are dotted and
        labelled where they are drawn (∝ M^−1/2 beside the skewness, ∝ M^−1 beside the
        excess kurtosis; ∝ P^… against the participation number).
    """
    fig = Figure(figsize=(12.0, 7.0), layout="constrained")
    colours = tau_colours(be.tau0.values)
    axes = fig.subplots(2, 2, squeeze=False)
    m = be.n_sources.values.astype(float)
    for j, stat in enumerate(be.statistic.values):
        ref = float(be.reference_slope.sel(statistic=stat))
        for row, (xname, yname, xlabel) in enumerate(
            (
                ("n_sources", "value", "number of sources $M$"),
                ("participation", "participation_value", "participation number $P$"),
            )
        ):
            ax = axes[row, j]
            prefix = "" if row == 0 else "participation_"
            for tau in be.tau0.values:
                for source, style in (("simulation", "o"), ("theory", "--")):
                    b = be.sel(source=source, statistic=stat, inertia=inertia, tau0=tau)
                    x = m if row == 0 else b[xname].values
                    y = b[yname].values
                    if not np.isfinite(y).any():
                        continue
                    slope = float(b[prefix + "slope"])
                    label = f"{source}, {tau_label(tau)}, slope {fmt(slope, 2)}"
                    if source == "simulation":
                        err = b["stderr" if row == 0 else "participation_stderr"].values
                        ax.errorbar(
                            x, y, yerr=err, fmt=style, ms=4, color=colours[float(tau)], label=label
                        )
                    else:
                        ax.plot(x, y, style, color=colours[float(tau)], label=label)
            xs = m if row == 0 else be[xname].sel(inertia=inertia).values.ravel()
            xs = xs[np.isfinite(xs) & (xs > 0)]
            if xs.size:
                x0, x1 = xs.min(), xs.max()
                y0 = np.nanmax(be[yname].sel(statistic=stat, inertia=inertia).values)
                if np.isfinite(y0) and y0 > 0:
                    _reference_slope(ax, x0, x1, y0, ref, "M" if row == 0 else "P")
            log_axes(ax, m if row == 0 else None)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(f"|{STATISTIC_NAMES[stat]}|")
            if j == len(be.statistic.values) - 1:
                outside_legend(ax)
    fig.suptitle(f"Berry–Esseen convergence, inertia: {inertia}")
    return fig


def _slope_text(ref: float) -> str:
    """``−1/2``, ``−1``: a reference exponent as a fraction (mathtext)."""
    frac = Fraction(ref).limit_denominator(8)
    sign = "-" if frac < 0 else ""
    num, den = abs(frac.numerator), frac.denominator
    return f"{sign}{num}" if den == 1 else f"{sign}{num}/{den}"


def _reference_slope(ax, x0, x1, y0, ref: float, var: str) -> None:
    """The dotted reference line y ∝ x^ref from (x0, y0), labelled at its right end.

    The label sits on the line itself (not in the legend), so each panel names the slope
    it draws: ∝ M^−1/2 beside the skewness, ∝ M^−1 beside the excess kurtosis.
    """
    y1 = y0 * (x1 / x0) ** ref
    ax.plot([x0, x1], [y0, y1], ":", color="k")
    ax.annotate(
        f"$\\propto {var}^{{{_slope_text(ref)}}}$",
        xy=(x1, y1),
        xytext=(-4, 6),
        textcoords="offset points",
        ha="right",
        va="bottom",
        fontsize=LEGEND_FONTSIZE + 1,
        bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none", alpha=0.8),
    )


#: Colours of the source correlations ρ, in increasing order (independent sources first).
_RHO_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
_AXIS_LABELS = {"skewness": "|skewness|", "kurtosis": "excess kurtosis"}


def correlated_berry_esseen_figure(be, inertia) -> Figure:
    """|Skewness| and excess kurtosis against M for each source correlation ρ.

    One row per τ₀, one column per statistic, one colour per ρ: the simulation as markers
    with their standard errors, the theory for the same placements as lines, and the
    saturation level the theory predicts (the common factor's standardized response,
    ``predicted_saturation``) dashed, and the common factor's part at each M
    (``common_floor``, what the independent sources leave) dotted. Log–log axes; the legend sits outside the data.

    Parameters
    ----------
    be : xarray.Dataset
        :func:`gridnoise.analysis.berry_esseen` of a store with a ``correlation`` axis.
    inertia : str
        The inertia label drawn.
    """
    taus = be.tau0.values
    fig = Figure(figsize=(9.5, 3.4 * len(taus) + 0.6), layout="constrained")
    axes = fig.subplots(len(taus), 2, squeeze=False)
    m = be.n_sources.values.astype(float)
    handles = {}
    for row, tau in enumerate(taus):
        for col, stat in enumerate(("skewness", "kurtosis")):
            ax = axes[row, col]
            for k, rho in enumerate(be.correlation.values):
                b = be.sel(statistic=stat, inertia=inertia, tau0=tau, correlation=rho)
                _draw_rho(ax, b, m, float(rho), _RHO_COLOURS[k % len(_RHO_COLOURS)], handles)
            log_axes(ax, m)
            ax.set_xlabel("number of sources $M$", fontsize=10)
            ax.set_ylabel(_AXIS_LABELS[stat], fontsize=10)
            ax.tick_params(labelsize=9)
            ax.set_title(f"$\\tau_0$ = {float(tau):g} s", fontsize=10)
    fig.legend(
        list(handles.values()), list(handles), loc="outside right center", fontsize=9, frameon=False
    )
    fig.suptitle(f"Berry–Esseen under correlated sources, inertia: {inertia}", fontsize=11)
    return fig


def _draw_rho(ax, b, m, rho, colour, handles) -> None:
    """Simulation, theory and predicted saturation of one ρ on one panel."""
    sim = b.value.sel(source="simulation").values
    if np.isfinite(sim).any():
        h = ax.errorbar(
            m, sim, yerr=b.stderr.sel(source="simulation").values, fmt="o", ms=4, color=colour
        )
        handles.setdefault(f"ρ = {rho:g}, simulation", h)
    theory = b.value.sel(source="theory").values
    if np.isfinite(theory).any():
        (h,) = ax.plot(m, theory, "-", color=colour)
        handles.setdefault(f"ρ = {rho:g}, theory", h)
    if rho > 0 and "predicted_saturation" in b:
        level = np.broadcast_to(b.predicted_saturation.values, m.shape)
        (h,) = ax.plot(m, level, "--", color=colour)
        handles.setdefault(f"ρ = {rho:g}, common-factor level", h)
    if rho > 0 and "common_floor" in b:
        (h,) = ax.plot(m, b.common_floor.values, ":", color=colour)
        handles.setdefault(f"ρ = {rho:g}, common part", h)


def correlated_berry_esseen_table(be) -> list[str]:
    """Markdown lines: per statistic, inertia, τ0 and ρ the small-M slopes, the fitted
    saturation S (simulation and theory) and the level the theory predicts."""
    rows = []
    largest = be.n_sources[-1]
    for stat in be.statistic.values:
        for inertia in be.inertia.values:
            for tau in be.tau0.values:
                for rho in be.correlation.values:
                    b = be.sel(statistic=stat, inertia=inertia, tau0=tau, correlation=rho)
                    share = b.common_share.sel(n_sources=largest) if "common_share" in b else None
                    floor = b.common_floor.sel(n_sources=largest) if "common_floor" in b else None
                    rows.append(
                        [
                            str(stat),
                            str(inertia),
                            fmt(tau),
                            fmt(rho),
                            _with_ci(b.sel(source="simulation"), "small_m_slope"),
                            _with_ci(b.sel(source="theory"), "small_m_slope"),
                            _with_ci(b.sel(source="simulation"), "saturation"),
                            _with_ci(b.sel(source="theory"), "saturation"),
                            fmt(b.predicted_saturation.sel(n_sources=largest))
                            if "n_sources" in b.predicted_saturation.dims
                            else fmt(b.predicted_saturation),
                            "—" if floor is None else fmt(floor),
                            "—" if share is None else fmt(share),
                        ]
                    )
    head = [
        "statistic",
        "inertia",
        "τ0 (s)",
        "ρ",
        f"sim. slope, M ≤ {be.attrs.get('small_m', '')}",
        "theory slope",
        "sim. saturation S",
        "theory S",
        f"predicted level (M = {int(largest)})",
        "common part",
        "common share",
    ]
    return (
        [
            "## Berry–Esseen under correlated sources",
            "",
            "Per source correlation ρ: log–log slopes at small M, the saturation S of a fit "
            "value ≈ A M^(−q) + S (q = 1/2 for |skewness|, 1 for the kurtosis), with 95 % "
            "intervals, and the level the theory predicts once the common factor dominates "
            "(its response's standardized cumulant), the common factor's part of the "
            "statistic (what the independent sources leave) and its share of the variance, "
            "all for the typical node at the largest M.",
            "",
        ]
        + table(head, rows)
        + [""]
    )


def _with_ci(b, name: str) -> str:
    lo, hi = float(b[f"{name}_ci_low"]), float(b[f"{name}_ci_high"])
    ci = "" if np.isnan(lo) and np.isnan(hi) else f" [{fmt(lo)}, {fmt(hi)}]"
    return f"{fmt(b[name])}{ci}"
