"""What the report's figures say: each Berry–Esseen panel names the reference slope it
draws, each distance-decay panel its decay lengths with their intervals (or that they are
not constrained), hop axes tick at whole hops and log axes never overlap their labels."""

from __future__ import annotations

import re

import numpy as np
import pytest
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator

from gridnoise.analysis import berry_esseen, distance_decay, synthetic_dataset
from gridnoise.figures import (
    FIGURE_STYLE,
    berry_esseen_figure,
    decay_length_text,
    distance_decay_figure,
    hop_ticks,
)
from gridnoise.figures._common import log_axes
from gridnoise.marks import fit_flag


@pytest.fixture(scope="module")
def ds():
    return synthetic_dataset(inertia=("homogeneous",), samples=2e5, seed=7)


def _annotations(ax) -> list[str]:
    return [t.get_text() for t in ax.texts]


def test_each_berry_esseen_panel_labels_the_reference_slope_it_draws(ds):
    with rc_context(FIGURE_STYLE):
        fig = berry_esseen_figure(berry_esseen(ds), "homogeneous")
    axes = np.array(fig.get_axes()).reshape(2, 2)
    want = [[r"M^{-1/2}", r"M^{-1}"], [r"P^{-1/2}", r"P^{-1}"]]
    for row in range(2):
        for col in range(2):
            (text,) = _annotations(axes[row, col])
            assert text == rf"$\propto {want[row][col]}$", (row, col)
    # the legends keep the data only: no key "slope -1" that reads as every panel's
    for ax in fig.get_axes():
        legend = ax.get_legend()
        if legend is not None:
            assert not any(t.get_text().startswith("slope") for t in legend.get_texts())


def test_each_decay_panel_states_its_decay_lengths_with_intervals_or_not_constrained(ds):
    sim, theory = distance_decay(ds, source="simulation"), distance_decay(ds, source="theory")
    with rc_context(FIGURE_STYLE):
        fig = distance_decay_figure(ds, sim, theory, "homogeneous", 1, {}, True)
    axes = np.array(fig.get_axes()).reshape(2, 2)
    constrained = unconstrained = 0
    for i, stat in enumerate(theory.statistic.values):
        for j, tau in enumerate(theory.tau0.values):
            title = axes[i, j].get_title().splitlines()
            assert title[0] == f"$\\tau_0$ = {tau:g} s"
            for line, dd, name in ((title[1], sim, "simulation"), (title[2], theory, "theory")):
                c = dd.sel(statistic=stat, inertia="homogeneous", tau0=tau, n_sources=1)
                assert line == f"{name}: {decay_length_text(c)}"
                if fit_flag(c.decay_length, c.decay_length_ci_low, c.decay_length_ci_high):
                    assert line == f"{name}: ℓ not constrained"
                    unconstrained += 1
                else:
                    got = [float(v) for v in re.findall(r"[\d.]+(?:e[+-]?\d+)?", line)]
                    lo, hi = float(c.decay_length_ci_low), float(c.decay_length_ci_high)
                    assert got == pytest.approx([float(c.decay_length), lo, hi], rel=5e-3)
                    constrained += 1
    # the short τ0 decays (ℓ = 1.5 hops for the skewness) and the long one barely does
    assert constrained >= 4 and unconstrained >= 1
    assert "simulation: ℓ = 1.45 hops [1.42, 1.49]" in axes[0, 0].get_title()


def _drawn_ticks(axis):
    lo, hi = sorted(axis.get_view_interval())
    locs = np.asarray(axis.get_majorticklocs())
    return locs[(locs >= lo) & (locs <= hi)]


def test_hop_axes_tick_at_whole_hops(ds):
    sim, theory = distance_decay(ds, source="simulation"), distance_decay(ds, source="theory")
    with rc_context(FIGURE_STYLE):
        fig = distance_decay_figure(ds, sim, theory, "homogeneous", 1, {}, True)
    FigureCanvasAgg(fig).draw()
    for ax in fig.get_axes():
        ticks = _drawn_ticks(ax.xaxis)
        assert ticks.size >= 2 and np.all(ticks == np.round(ticks)), ticks
    fig = Figure(figsize=(3.0, 2.0))
    ax = fig.subplots()
    ax.plot([0, 1, 2], [1.0, 0.5, 0.2])  # three hops: a plain axis ticks every 0.25
    hop_ticks(ax.xaxis)
    FigureCanvasAgg(fig).draw()
    assert _drawn_ticks(ax.xaxis).tolist() == [0.0, 1.0, 2.0]


def _overlaps(fig, axis, vertical: bool) -> int:
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    lo, hi = sorted(axis.get_view_interval())
    boxes = sorted(
        (
            t.get_window_extent(renderer)
            for tick in axis.get_major_ticks()
            if lo <= tick.get_loc() <= hi
            for t in [tick.label1]
            if t.get_visible() and t.get_text()
        ),
        key=lambda b: b.y0 if vertical else b.x0,
    )
    if vertical:
        return sum(a.y1 > b.y0 for a, b in zip(boxes, boxes[1:], strict=False))
    return sum(a.x1 > b.x0 for a, b in zip(boxes, boxes[1:], strict=False))


@pytest.mark.parametrize("height", [1.2, 1.8, 3.0])
def test_log_axes_never_overlap_their_tick_labels(height):
    """Four decades on a short panel (a small grid's kurtosis falls that far): the 1-2-5
    labels are thinned until they fit; 1-2-5 everywhere would overlap."""

    def panel(locator=None):
        fig = Figure(figsize=(3.0, height), layout="constrained")
        ax = fig.subplots()
        ax.plot([1, 60], [0.002, 20.0], "o")
        log_axes(ax)
        if locator is not None:
            ax.yaxis.set_major_locator(locator)
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        return fig, ax

    with rc_context(FIGURE_STYLE):
        fig, ax = panel()
        assert _overlaps(fig, ax.yaxis, vertical=True) == 0
        assert _overlaps(fig, ax.xaxis, vertical=False) == 0
        assert len(_drawn_ticks(ax.yaxis)) >= 2
        if height == 1.8:  # 1-2-5 at every decade: thirteen labels on 1.3 inches
            fig, ax = panel(LogLocator(subs=(1.0, 2.0, 5.0)))
            assert _overlaps(fig, ax.yaxis, vertical=True) > 0
