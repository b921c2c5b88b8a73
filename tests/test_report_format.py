"""`gridnoise report --format png|pdf|svg` and `--dpi`: vector PDF and SVG (paths and
text, no embedded raster), the PNG's resolution and size, and refusals of wrong values."""

from __future__ import annotations

import re
import textwrap
import zlib
from xml.etree import ElementTree

import numpy as np
import pytest
from PIL import Image

from gridnoise.analysis import synthetic_dataset
from gridnoise.cli import main
from gridnoise.report import write_report


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("formats") / "synthetic.zarr"
    synthetic_dataset(inertia=("homogeneous",), samples=2e5, seed=7).to_zarr(path)
    return path


THEORY_ONLY = textwrap.dedent("""\
    name: formats
    seed: 2
    grid: {case: case118}
    inertia: {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: 1.0, kurtosis: 2.0, tau0: [0.5]}
    sources: {n_sources: [1, 2], placements: 2}
    simulation: false
    report: {node_panels: true, map: true}
    """)


@pytest.fixture(scope="module")
def real_store(tmp_path_factory):
    """A real (theory-only, seconds) sweep store written by ``gridnoise run``."""
    tmp = tmp_path_factory.mktemp("formats-real")
    cfg = tmp / "formats.yaml"
    cfg.write_text(THEORY_ONLY)
    store = tmp / "formats.zarr"
    assert main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"]) == 0
    return store


def _report(store, out, **options) -> list[str]:
    write_report(store, out, **options)
    return sorted(p.name for p in out.iterdir())


def _pdf_streams(data: bytes) -> list[bytes]:
    out = []
    for m in re.finditer(rb"stream\r?\n(.*?)\r?\nendstream", data, re.S):
        try:
            out.append(zlib.decompress(m.group(1)))
        except zlib.error:
            out.append(m.group(1))
    return out


def test_pdf_figures_are_vector_paths_without_raster_images(store, tmp_path):
    names = _report(store, tmp_path / "pdf", format="pdf")
    figures = [n for n in names if n != "summary.md"]
    assert figures and all(n.endswith(".pdf") for n in figures)
    summary = (tmp_path / "pdf" / "summary.md").read_text(encoding="utf-8")
    for name in figures:
        data = (tmp_path / "pdf" / name).read_bytes()
        assert data.startswith(b"%PDF-")
        assert b"/Subtype /Image" not in data, name  # no embedded bitmap
        ops = b"".join(_pdf_streams(data))
        assert len(re.findall(rb"\s[\d.\-]+ [\d.\-]+ l\b", ops)) > 50, name  # line segments
        assert b"/FontFile2" in data, name  # TrueType text, not glyph bitmaps
        assert f"]({name})" in summary


def test_svg_figures_are_vector_paths_with_text(store, tmp_path):
    names = _report(store, tmp_path / "svg", format="svg")
    figures = [n for n in names if n != "summary.md"]
    assert figures and all(n.endswith(".svg") for n in figures)
    for name in figures:
        root = ElementTree.parse(tmp_path / "svg" / name).getroot()
        tags = [el.tag.rsplit("}", 1)[-1] for el in root.iter()]
        assert "image" not in tags, name
        assert tags.count("path") > 20 and "text" in tags, name


@pytest.mark.parametrize("dpi", [72, 300])
def test_png_dpi_sets_the_resolution_and_the_pixel_size(store, tmp_path, dpi):
    names = _report(store, tmp_path / "dpi", dpi=dpi)
    name = next(n for n in names if n.endswith(".png"))
    _report(store, tmp_path / "default")
    with Image.open(tmp_path / "dpi" / name) as im, Image.open(tmp_path / "default" / name) as ref:
        assert np.allclose(im.info["dpi"], dpi, atol=0.5)
        assert np.allclose(ref.info["dpi"], 200, atol=0.5)  # the default
        assert abs(im.size[0] / ref.size[0] - dpi / 200) < 0.02


def test_the_report_command_writes_pdf_and_png_at_a_dpi(real_store, tmp_path, capsys):
    pdf = tmp_path / "pdf"
    assert main(["report", str(real_store), "-o", str(pdf), "--format", "pdf"]) == 0
    written = capsys.readouterr().out.split()
    assert any(w.endswith("node_panels_homogeneous_m_1.0_d_0.5.pdf") for w in written)
    for w in written:
        assert w.endswith((".pdf", "summary.md")), w
        if w.endswith(".pdf"):
            assert b"/Subtype /Image" not in (pdf / w.rsplit("/", 1)[-1]).read_bytes()
    png = tmp_path / "png"
    assert main(["report", str(real_store), "-o", str(png), "--dpi", "96"]) == 0
    with Image.open(png / "node_panels_homogeneous_m_1.0_d_0.5.png") as im:
        assert np.allclose(im.info["dpi"], 96, atol=0.5)


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--format", "jpg"], "invalid choice: 'jpg'"),
        (["--dpi", "0"], "must be a positive number"),
        (["--dpi", "many"], "not a number"),
    ],
)
def test_wrong_format_or_dpi_is_refused_before_writing(
    real_store, tmp_path, capsys, option, message
):
    out = tmp_path / "never"
    with pytest.raises(SystemExit) as exc:
        main(["report", str(real_store), "-o", str(out), *option])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
