"""What a figure draws, as a digest and as data: the digest follows the data, the style
and the text of a figure and not the last bits of its numbers; a figure's recipe (its
function and data) survives the round trip through text and can be trimmed to what it
draws."""

from __future__ import annotations

from functools import partial

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

import gridnoise.figures._digest as digest_module
from gridnoise.analysis import synthetic_dataset
from gridnoise.figures import FIGURE_STYLE, figure_digest, figure_digest_lines
from gridnoise.recipes import FigureRecipe, drawing_style
from gridnoise.report import build_report


def _figure(y, *, lw=1.4, label="data", colour="tab:blue", locator=None) -> Figure:
    fig = Figure(figsize=(4.0, 3.0))
    ax = fig.subplots()
    ax.plot(np.arange(y.size), y, lw=lw, color=colour, label=label)
    ax.scatter(y[:50], y[50:100], s=4)
    ax.set_xlabel("time (s)")
    ax.legend()
    if locator is not None:
        ax.xaxis.set_major_locator(locator)
    return fig


@pytest.fixture(scope="module")
def values():
    return np.random.default_rng(3).lognormal(size=20_000)


def test_the_same_figure_drawn_twice_has_the_same_digest(values):
    assert figure_digest(_figure(values)) == figure_digest(_figure(values.copy()))
    lines = figure_digest_lines(_figure(values))
    assert any("label = 'data'" in line for line in lines)
    assert any("text = 'time (s)'" in line for line in lines)


@pytest.mark.parametrize(
    "change",
    [
        "a value",
        "the line width",
        "the colour",
        "the label",
        "the tick locator",
    ],
)
def test_the_digest_changes_with_the_data_the_style_and_the_text(values, change):
    base = figure_digest(_figure(values))
    y = values.copy()
    kw = {}
    if change == "a value":
        y[123] *= 1 + 1e-6
    elif change == "the line width":
        kw["lw"] = 1.5
    elif change == "the colour":
        kw["colour"] = "tab:red"
    elif change == "the label":
        kw["label"] = "data, τ0 = 1 s"
    else:
        kw["locator"] = MaxNLocator(integer=True)
    assert figure_digest(_figure(y, **kw)) != base


def test_the_digest_does_not_see_the_last_bits_of_the_numbers(values, monkeypatch):
    """Another CPU may round a computed value differently in its last bits: two ulps up
    or down on every value leave the digest as it was (numbers enter it rounded to
    SIGNIFICANT_DIGITS), while all 17 digits would see them."""
    rng = np.random.default_rng(4)
    steps = rng.integers(-2, 3, size=values.size)
    nudged = values.copy()
    for k in (1, 2):
        nudged = np.where(steps >= k, np.nextafter(nudged, np.inf), nudged)
        nudged = np.where(steps <= -k, np.nextafter(nudged, -np.inf), nudged)
    assert np.count_nonzero(nudged != values) > 0.7 * values.size
    assert figure_digest(_figure(nudged)) == figure_digest(_figure(values))
    zero, noise = values.copy(), values.copy()  # a difference of equal terms: 0 or ±1e-17
    zero[7], noise[7] = 0.0, -2.2e-17
    assert figure_digest(_figure(noise)) == figure_digest(_figure(zero))
    monkeypatch.setattr(digest_module, "SIGNIFICANT_DIGITS", 17)
    assert figure_digest(_figure(nudged)) != figure_digest(_figure(values))


@pytest.fixture(scope="module")
def recipes():
    ds = synthetic_dataset(shape=(3, 4), n_sources=(1, 2, 4), inertia=("homogeneous",), seed=5)
    thunks: dict = {}
    with drawing_style():
        build_report(ds, recipes=thunks)
    return {name: FigureRecipe.of(thunk).loaded() for name, thunk in thunks.items()}


def test_every_report_figure_has_a_recipe_that_round_trips_through_text(recipes):
    assert sorted(recipes) == [
        "berry_esseen_homogeneous.png",
        "distance_decay_homogeneous.png",
        "theory_vs_simulation.png",
    ]
    for name, recipe in recipes.items():
        text = recipe.encode()
        assert text.isascii(), name
        back = FigureRecipe.decode(text)
        assert back.function == recipe.function
        assert back.digest() == recipe.digest(), name


def test_a_trimmed_recipe_keeps_what_is_drawn_and_drops_the_rest(recipes):
    recipe = recipes["theory_vs_simulation.png"]  # simulation against theory per node
    full = recipe.args[0]
    trimmed = recipe.trimmed()
    kept = set(trimmed.args[0].data_vars)
    assert kept < set(full.data_vars)
    assert {"skewness", "skewness_stderr", "theory_skewness", "variance"} <= kept
    assert not {"done", "distance", "is_source"} & kept
    assert trimmed.digest() == recipe.digest()
    assert len(trimmed.encode()) < len(recipe.encode())


def test_the_users_matplotlibrc_does_not_change_a_recipes_digest(recipes):
    recipe = recipes["theory_vs_simulation.png"]
    plain = recipe.digest()
    with mpl.rc_context({"lines.linewidth": 5.0, "font.size": 20, "lines.markersize": 12}):
        assert recipe.digest() == plain


def test_a_changed_figure_style_changes_a_recipes_digest(recipes, monkeypatch):
    recipe = recipes["berry_esseen_homogeneous.png"]
    plain = recipe.digest()
    monkeypatch.setitem(FIGURE_STYLE, "errorbar.capsize", 3)
    assert recipe.digest() != plain


def test_a_recipe_is_a_partial_of_a_figure_function_and_text_that_decodes():
    with pytest.raises(TypeError, match="not a partial of a gridnoise.figures function"):
        FigureRecipe.of(lambda: None)
    with pytest.raises(TypeError, match="not a partial of a gridnoise.figures function"):
        FigureRecipe.of(partial(print, 1))
    with pytest.raises(ValueError, match="not a figure recipe"):
        FigureRecipe.decode("bm90IGFuIG5weg==")
    with pytest.raises(ValueError, match="no figure function 'os_system'"):
        FigureRecipe("os_system").draw()
