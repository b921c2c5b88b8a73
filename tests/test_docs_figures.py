"""docs/figures/: every committed figure carries the fingerprint of the config that drew
it, the digest of what it draws and its data, and the check fails on a figure drawn from
another version of its config, drawn in another style or from other data than it
carries, or drawn without the metadata (the staleness tests; no sweep runs here)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image
from PIL.PngImagePlugin import PngInfo

from gridnoise import __version__
from gridnoise.docs import (
    FIGURES,
    check_figures,
    config_fingerprint,
    repository_root,
    save_doc_figure,
    select,
)
from gridnoise.figures import FIGURE_STYLE
from gridnoise.provenance import CONFIG, DATA, DIGEST, FINGERPRINT, VERSION, figure_metadata
from gridnoise.provenance import read_figure_metadata as read
from gridnoise.recipes import FigureRecipe

ROOT = repository_root()


def test_every_committed_figure_carries_its_configs_current_fingerprint():
    assert check_figures() == []
    committed = [f for f in FIGURES if (ROOT / "docs" / "figures" / f.name).is_file()]
    assert committed, "no figure of gridnoise.docs.FIGURES is committed"
    for fig in committed:
        meta = read(ROOT / "docs" / "figures" / fig.name)
        assert meta[FINGERPRINT] == config_fingerprint(fig.config), fig.name
        assert meta[CONFIG] == fig.config and meta[VERSION], fig.name
        assert len(meta[DIGEST]) == 64 and FigureRecipe.decode(meta[DATA]).function, fig.name


@pytest.fixture
def checkout(tmp_path) -> Path:
    """A checkout with figS2's config and committed figure (a real stamped PNG)."""
    (tmp_path / "configs").mkdir()
    (tmp_path / "docs" / "figures").mkdir(parents=True)
    shutil.copy(ROOT / "configs" / "figS2.yaml", tmp_path / "configs")
    shutil.copy(ROOT / "docs" / "figures" / "figS2-noise-series.png", tmp_path / "docs" / "figures")
    assert check_figures(tmp_path) == []
    return tmp_path


def _restamp(path: Path, text: dict[str, str]) -> None:
    with Image.open(path) as im:
        im.load()
        info = PngInfo()
        for k, v in text.items():
            info.add_text(k, v)
        im.save(path, pnginfo=info)


def test_a_figure_with_another_fingerprint_is_stale(checkout):
    png = checkout / "docs" / "figures" / "figS2-noise-series.png"
    meta = read(png)
    _restamp(png, {**meta, FINGERPRINT: "0123456789abcdef"})
    (line,) = check_figures(checkout)
    assert line.startswith(
        "docs/figures/figS2-noise-series.png: stale (drawn from 0123456789abcdef"
    )


def test_a_figure_without_the_metadata_fails_the_check(checkout):
    png = checkout / "docs" / "figures" / "figS2-noise-series.png"
    _restamp(png, {})
    (line,) = check_figures(checkout)
    assert line == (
        "docs/figures/figS2-noise-series.png: no metadata (no gridnoise-config-fingerprint)"
    )


def test_a_result_shaping_config_change_makes_the_figure_stale_and_a_comment_does_not(checkout):
    cfg = checkout / "configs" / "figS2.yaml"
    text = cfg.read_text()
    cfg.write_text("# a new comment line\n" + text)
    assert check_figures(checkout) == []
    cfg.write_text(text.replace("seed: 20226", "seed: 20227"))
    (line,) = check_figures(checkout)
    assert "stale" in line and "configs/figS2.yaml is now" in line


def _stamp(meta: dict[str, str]) -> dict[str, str]:
    """The provenance of a committed figure without its digest and data."""
    return {k: v for k, v in meta.items() if k in (FINGERPRINT, VERSION, CONFIG)}


def test_a_figure_drawn_in_another_style_fails_the_check(checkout, monkeypatch):
    """A PNG drawn by the docs tool from the same data while the style was another (larger
    axis labels) is stale once the style is today's again; drawn in today's style, fresh."""
    png = checkout / "docs" / "figures" / "figS2-noise-series.png"
    meta = read(png)
    recipe = FigureRecipe.decode(meta[DATA])
    with monkeypatch.context() as m:
        m.setitem(FIGURE_STYLE, "axes.labelsize", 12)
        save_doc_figure(recipe, png, _stamp(meta))
        assert check_figures(checkout) == []  # fresh while that is the style
    assert read(png)[DIGEST] != meta[DIGEST]
    (line,) = check_figures(checkout)
    assert line.startswith(
        "docs/figures/figS2-noise-series.png: stale (drawn differently: noise_series_figure "
        "now draws digest "
    )
    save_doc_figure(recipe, png, _stamp(meta))
    assert check_figures(checkout) == []


def test_a_figure_carrying_other_data_than_it_was_drawn_from_fails_the_check(checkout):
    png = checkout / "docs" / "figures" / "figS2-noise-series.png"
    meta = read(png)
    recipe = FigureRecipe.decode(meta[DATA])
    ds = recipe.args[0].copy()
    ds["noise_series"] = ds.noise_series * 1.001
    other = FigureRecipe(recipe.function, (ds, *recipe.args[1:]), recipe.kwargs)
    _restamp(png, {**meta, DATA: other.encode()})
    (line,) = check_figures(checkout)
    assert "stale (drawn differently" in line


def test_a_figure_without_the_digest_of_what_it_draws_fails_the_check(checkout):
    png = checkout / "docs" / "figures" / "figS2-noise-series.png"
    _restamp(png, _stamp(read(png)))
    (line,) = check_figures(checkout)
    assert line == (
        "docs/figures/figS2-noise-series.png: no digest of what is drawn (no "
        "gridnoise-figure-digest and gridnoise-figure-data: drawn before they were stored)"
    )


def test_a_figure_whose_data_no_longer_draw_fails_the_check(checkout):
    png = checkout / "docs" / "figures" / "figS2-noise-series.png"
    meta = read(png)
    recipe = FigureRecipe.decode(meta[DATA])
    broken = FigureRecipe(recipe.function, (recipe.args[0].drop_vars("noise_series"),))
    _restamp(png, {**meta, DATA: broken.encode()})
    (line,) = check_figures(checkout)
    assert line.startswith("docs/figures/figS2-noise-series.png: stale (its data no longer draw")


def test_a_figure_file_not_in_the_table_fails_the_check(checkout):
    shutil.copy(
        checkout / "docs" / "figures" / "figS2-noise-series.png",
        checkout / "docs" / "figures" / "orphan.png",
    )
    assert check_figures(checkout) == ["docs/figures/orphan.png: not in gridnoise.docs.FIGURES"]


@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_the_metadata_round_trips_through_every_format(tmp_path, fmt):
    ds = xr.Dataset(attrs={"config": "name: demo\nseed: 1\n", "sweep_config_fingerprint": "abc123"})
    fig = Figure()
    FigureCanvasAgg(fig)
    fig.add_subplot().plot([0, 1])
    path = tmp_path / f"f.{fmt}"
    fig.savefig(path, metadata=figure_metadata(ds, fmt))
    assert read(path) == {FINGERPRINT: "abc123", VERSION: __version__, CONFIG: "demo"}


def test_select_takes_names_stems_prefixes_and_configs_and_refuses_the_rest():
    assert [f.name for f in select(["figS2"])] == ["figS2-noise-series.png"]
    assert [f.config for f in select(["fig1"])] == ["fig1-small", "fig1-small"]
    assert select(["fig4-small"])[0].name == "fig4-small-angle-distributions.png"
    with pytest.raises(ValueError, match="--only: no figure 'fig9'"):
        select(["fig9"])
    p = subprocess.run(
        [sys.executable, "-m", "gridnoise.docs", "--only", "fig9"], capture_output=True, text=True
    )
    assert p.returncode == 2
    assert p.stderr.startswith("gridnoise: error: --only: no figure 'fig9'; figures: ")
    assert len(p.stderr.strip().splitlines()) == 1
