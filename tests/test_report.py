"""`write_report` on synthetic contract stores: files, labelled figures, summary rows."""

import re

import numpy as np
import pytest
import xarray as xr

from gridnoise.analysis import synthetic_dataset
from gridnoise.report import build_report, write_report


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "synthetic.zarr"
    ds = synthetic_dataset(inertia=("homogeneous",), samples=2e5, failed=1, not_done=2, seed=7)
    ds.to_zarr(path)
    return path


@pytest.fixture(scope="module")
def built(store):
    return build_report(store)


def _rows(text: str, first: str) -> list[list[str]]:
    return [
        [c.strip() for c in line.strip("|").split("|")]
        for line in text.splitlines()
        if line.startswith(f"| {first} |")
    ]


def test_report_writes_figures_and_summary(store, tmp_path):
    paths = write_report(store, tmp_path / "out")
    names = [p.name for p in paths]
    assert names == [
        "distance_decay_homogeneous.png",
        "berry_esseen_homogeneous.png",
        "theory_vs_simulation.png",
        "summary.md",
    ]
    for p in paths[:-1]:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = paths[-1].read_text(encoding="utf-8")
    for heading in (
        "## Store",
        "## Agreement",
        "## Distance decay (M = 1)",
        "## Berry–Esseen slopes",
        "## Figures",
    ):
        assert heading in text
    assert "| jobs | 24 total, 21 done, 1 failed |" in text
    assert "| tau0 (s) | 0.05, 5.0 |" in text
    assert "a3 = -0.5, a4 = 2 (from config)" in text
    for name in names[:-1]:
        assert f"]({name})" in text


def test_summary_numbers_match_the_truth(built):
    _, text = built
    agree = _rows(text, "homogeneous")
    # agreement rows: inertia, τ0, statistic, fraction, nodes, mean z, rms z, flag
    fractions = [float(r[3]) for r in agree if len(r) == 8]
    assert len(fractions) == 6 and all(0.85 < f <= 1.0 for f in fractions)
    # the flag marks exactly the rows below 0.9 within 2σ
    assert all(r[7] == ("!" if float(r[3]) < 0.9 else "") for r in agree if len(r) == 8)
    # decay rows: the simulated short-τ0 skewness decays with ℓ = 1.5 hops (the interval's
    # coverage is tested in test_analysis; here the summary must carry a sensible one)
    row = next(
        r
        for r in _rows(text, "simulation")
        if r[1:5] == ["hops", "skewness", "homogeneous", "0.05"]
    )
    ell = float(row[5].split()[0])
    low, high = (float(v) for v in re.findall(r"[-\d.e]+", row[6]))
    assert abs(ell - 1.5) < 0.1 and 1.2 < low <= ell <= high < 1.8
    assert row[5].endswith("hops") and len(row) == 10
    assert row[9] == ""  # a bounded interval: constrained, not marked
    assert float(row[7]) > 10 * abs(float(row[8]))  # amplitude A against the offset c
    resistance = [r for r in _rows(text, "simulation") if r[1] == "resistance"]
    assert resistance and all(r[5].endswith(" pu") for r in resistance)
    # Berry–Esseen rows: statistic, nodes, inertia, τ0, sim, theory, sim P, theory P,
    # asymptotic; one per node class and τ0
    be = [r for r in _rows(text, "kurtosis") if len(r) == 9]
    assert len(be) == 6 and {r[8] for r in be} == {"-1"}
    assert sorted({r[1] for r in be}) == ["all", "nonsource", "source"]
    assert all(r[4] != "—" and "[" in r[4] for r in be)


#: Quantities without a unit (dimensionless statistics, counts): named, no "(1)".
DIMENSIONLESS = ("skewness", "kurtosis", "hops", "number of sources", "participation number")


def test_figures_have_labelled_axes_and_legends(built):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figures, _ = built
    for name, fig in figures.items():
        axes = fig.get_axes()
        assert axes, name
        for ax in axes:
            # every axis names its quantity, with its unit in parentheses unless it has none
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert label, name
                assert re.search(r"\(.+\)$", label) or any(d in label for d in DIMENSIONLESS), (
                    name,
                    label,
                )
                assert "(1)" not in label and "rad2" not in label and "τ0" not in label, label
        legends = [ax.get_legend() for ax in axes if ax.get_legend() is not None]
        assert legends, name
        renderer = FigureCanvasAgg(fig).get_renderer()
        for ax in axes:
            legend = ax.get_legend()
            if legend is None:
                continue
            assert all(t.get_fontsize() >= 9 for t in legend.get_texts()), name
            # outside the data: to the right of the axes' frame
            box, frame = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
            assert box.x0 >= frame.x1 - 1, name


def test_theory_only_single_m_store_skips_with_notes(tmp_path):
    ds = synthetic_dataset(n_sources=(1,), inertia=("flat inertia",), simulation=False)
    ds.to_zarr(tmp_path / "theory.zarr")
    paths = write_report(xr.open_zarr(tmp_path / "theory.zarr"), tmp_path / "out")
    assert [p.name for p in paths] == ["distance_decay_flat_inertia.png", "summary.md"]
    text = paths[-1].read_text(encoding="utf-8")
    assert "theory-only store" in text
    assert "one number of sources only: Berry–Esseen analysis skipped" in text
    assert "## Agreement" not in text and "## Berry–Esseen" not in text
    assert _rows(text, "theory")


def test_a_failing_section_is_noted_not_fatal(tmp_path):
    ds = synthetic_dataset(inertia=("h",)).drop_vars(["distance", "resistance_distance"])
    ds.attrs = {}
    paths = write_report(ds, tmp_path)
    text = paths[-1].read_text(encoding="utf-8")
    assert "distance decay (simulation, hops) failed: KeyError" in text
    assert "berry_esseen_h.png" in [p.name for p in paths]
    assert "# gridnoise report: store" in text
    assert not np.isnan(float(_rows(text, "skewness")[0][3].split()[0]))
