"""The paper-figure configs and figures: configs parse and validate, per-τ0 noise, the
optional job outputs (histograms, noise samples, Green's functions, map) and the report
files; the prefactors stated on Fig. G against the exact short-τ0 theory."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from gridnoise.cli import main
from gridnoise.config import ConfigError, load_config, parse_config
from gridnoise.figures import normalized_density, short_tau_prefactors, suggest_observers
from gridnoise.job import noise_for

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
FIGURE_CONFIGS = sorted(CONFIGS.glob("fig*.yaml"))
#: Configs that run in minutes: validated against their grid here.
SMALL = [
    p for p in FIGURE_CONFIGS if p.stem.endswith("-small") or p.stem.startswith(("figS1", "figS2"))
]
PNG = b"\x89PNG\r\n\x1a\n"


def test_every_paper_figure_has_a_config():
    stems = {p.stem for p in FIGURE_CONFIGS}
    for fig in ("fig1", "fig3", "fig4", "fig5", "fig6", "figG"):
        assert {fig, f"{fig}-small"} <= stems
    assert {"figS1-inside", "figS1-above", "figS2"} <= stems


@pytest.mark.parametrize("path", FIGURE_CONFIGS, ids=lambda p: p.stem)
def test_figure_config_parses_and_documents_itself(path):
    cfg, text = load_config(path)
    assert cfg.name == path.stem
    header = text.split("\nname:")[0]
    assert f"gridnoise run configs/{path.name}" in header and "gridnoise report" in header
    assert "RUNTIME_" not in header and "MEASURE_" not in header  # runtimes filled in
    first = header.split("):")[0]  # "# Paper Fig. N (... runtime ...):"
    assert "on 2 cores" in first and ("measured" in first or "estimated" in first)
    if "takes hours" in first:  # a full-size variant that takes hours has a reduced one
        assert (CONFIGS / f"{path.stem}-small.yaml").exists()


@pytest.mark.parametrize("path", SMALL, ids=lambda p: p.stem)
def test_small_figure_config_validates_against_its_grid(path):
    from gridnoise.jobs import prepare_sweep

    cfg, _text, ctx, space, template, _job = prepare_sweep(path)
    assert space.size >= 1
    if cfg.simulate and cfg.simulation.observe:
        assert template.sizes["observer"] == 5
        assert set(cfg.simulation.observe) <= set(ctx.grid.bus_numbers.tolist())


#: Every sweep config shipped (the cluster sample is a section to merge, not a sweep).
SWEEPS = sorted(p for p in CONFIGS.glob("*.yaml") if p.stem != "cluster-slurm")
#: Sweeps outside the figure set that run in minutes, or map the theory alone.
QUICK = [
    p
    for p in SWEEPS
    if not p.stem.startswith("fig")
    and (p.stem.endswith(("-small", "-theory")) or p.stem == "quickstart")
]


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.stem)
def test_every_shipped_sweep_parses_and_says_how_to_run_it(path):
    cfg, text = load_config(path)
    assert cfg.name == path.stem
    header = text.split("\nname:")[0]
    assert f"gridnoise run configs/{path.name}" in header


@pytest.mark.parametrize("path", QUICK, ids=lambda p: p.stem)
def test_quick_sweep_validates_against_its_grid(path):
    from gridnoise.jobs import prepare_sweep

    _cfg, _text, _ctx, space, _template, _job = prepare_sweep(path)
    assert space.size >= 1


def test_noise_parameters_per_tau0():
    base = textwrap.dedent("""\
        name: x
        seed: 1
        grid: {case: case118}
        inertia: {profile: homogeneous, m: 1.0, d: 0.5}
        sources: {n_sources: [1]}
        """)
    cfg = parse_config(
        base + "noise: {model: levy, sigma: 0.1, skewness: [-0.15, -1.4], "
        "kurtosis: [0.4, 18.9], tau0: [100.0, 0.2]}\n"
    )
    long, short = noise_for(cfg, 100.0), noise_for(cfg, 0.2)
    assert (long.skewness, long.kurtosis, long.tau0) == (-0.15, 0.4, 100.0)
    assert (short.skewness, short.kurtosis, short.tau0) == (-1.4, 18.9, 0.2)
    with pytest.raises(
        ConfigError,
        match="noise: give skewness as one value or one per tau0 "
        r"\(2 values\), got 3",
    ):
        parse_config(
            base + "noise: {model: levy, sigma: 0.1, skewness: [0, 0, 0], "
            "kurtosis: 1.0, tau0: [1.0, 2.0]}\n"
        )
    with pytest.raises(
        ConfigError, match=r"noise: \(skewness, kurtosis\) = \(3.0, 1.0\) is outside"
    ):
        parse_config(
            base + "noise: {model: levy, sigma: 0.1, skewness: [0.0, 3.0], "
            "kurtosis: [1.0, 1.0], tau0: [1.0, 2.0]}\n"
        )


def test_normalized_density_of_a_gaussian_histogram():
    rng = np.random.default_rng(0)
    x = 0.3 + 0.02 * rng.standard_normal(200_000)
    edges = 0.3 + 0.02 * np.linspace(-6, 6, 61)
    inside = np.histogram(x, edges)[0]
    counts = np.r_[np.sum(x < edges[0]), inside, np.sum(x >= edges[-1])]
    c, dens = normalized_density(counts, edges, x.mean(), x.var())
    width = c[1] - c[0]
    assert np.sum(dens) * width == pytest.approx(1.0, abs=1e-3)
    gauss = np.exp(-0.5 * c**2) / np.sqrt(2 * np.pi)
    assert np.max(np.abs(dens - gauss)) < 0.01


def test_suggested_observers_follow_the_sign_of_g1(shipped_grid, operating_point):
    """Near node: same sign of G1 = L+ as the source (same distribution, `eq:grth`); far
    nodes: the opposite sign (mirrored distribution), further and further away."""
    grid, op = shipped_grid("case118"), operating_point("case118")
    got = suggest_observers(grid, op, 69)
    assert got["source"] == [69] and got["hops"][69] == 0 and got["g1_sign"][69] == 1
    assert len(got["near"]) == 1 and got["g1_sign"][got["near"][0]] == 1
    assert 1 <= got["hops"][got["near"][0]] <= 2
    assert len(got["far"]) == 3 and all(got["g1_sign"][b] == -1 for b in got["far"])
    assert np.all(np.diff([got["hops"][b] for b in got["far"]]) >= 0)


NOISE_CONFIG = textwrap.dedent("""\
    name: tiny
    seed: 5
    grid: {case: case118}
    inertia: {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.05, skewness: [-0.15, -1.4], kurtosis: [0.4, 18.9],
            tau0: [5.0, 0.2]}
    sources: {n_sources: [1, 4], placements: 1, nested: true}
    simulation: {dt: 0.01, duration: 30.0, burn_in: 2.0, realisations: 4,
                 observe: [69, 70, 100, 1, 5], histogram_bins: 20, record_noise: 300}
    theory: {green_functions: true}
    report: {node_panels: true, map: true}
    """)


@pytest.fixture(scope="module")
def tiny_store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiny")
    cfg = tmp / "tiny.yaml"
    cfg.write_text(NOISE_CONFIG)
    store = tmp / "tiny.zarr"
    assert main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"]) == 0
    return store


def test_optional_job_outputs_are_in_the_store(tiny_store):
    ds = xr.open_zarr(tiny_store)
    assert ds.histogram.dims == ("inertia", "tau0", "n_sources", "placement", "observer", "bin")
    assert ds.observer.values.tolist() == [69, 70, 100, 1, 5]
    counts = ds.histogram.sum("bin")
    assert bool((counts == counts.max()).all())  # every sample binned (with under/overflow)
    assert ds.noise_series.sizes["step"] == 300 and ds.noise_series.attrs["units"] == "1"
    assert bool(np.isfinite(ds.noise_series).all()) and float(ds.noise_dt.max()) == 0.01
    for p in (1, 2, 3, 4):
        assert ds[f"green_g{p}"].dims == ("n_sources", "placement", "node")
    assert ds.bus_x.dims == ("node",) and ds.branch_from.dims == ("branch",)  # stored once
    assert ds.bus_x.sizes["node"] == 118 and ds.branch_from.sizes["branch"] > 118
    # the noise sample has its own stream: the simulated statistics do not depend on it
    from gridnoise.job import run_job
    from gridnoise.jobs import prepare_sweep

    text = NOISE_CONFIG.replace(", record_noise: 300", "")
    path = tiny_store.parent / "plain.yaml"
    path.write_text(text)
    _cfg, _t, _ctx, space, _tpl, _fn = prepare_sweep(path)
    job = space.job(0)
    plain = run_job(job.params, job.seed, config_text=text)
    first = ds.isel(inertia=0, tau0=0, n_sources=0, placement=0).compute()
    assert np.array_equal(plain.variance.values, first.variance.values)


def test_report_draws_the_paper_figures(tiny_store, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(tiny_store), "-o", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    for want in (
        "node_panels_homogeneous_m_1.0_d_0.5.png",
        "angle_distributions_homogeneous_m_1.0_d_0.5_M1.png",
        "angle_distributions_homogeneous_m_1.0_d_0.5_M4.png",
        "green_ratios.png",
        "noise_series.png",
        "theory_vs_simulation.png",
    ):
        assert want in names
        assert (out / want).read_bytes()[:8] == PNG
    text = (out / "summary.md").read_text(encoding="utf-8")
    notes = text.split("## Notes")[-1] if "## Notes" in text else ""
    assert "figure failed" not in notes


def test_green_ratio_prefactors_match_the_exact_short_tau0_theory(tmp_path):
    """Kuramoto nodes (m = 0, d = 1) at τ0 far below d/λ_N: the exact standardized
    cumulants equal (3/2^(3/2)) a3 (τ0/d)^(1/2) G3/G2^(3/2) and a4 (τ0/d) G4/G2², the
    prefactors the Fig. G figure states (`short_tau_cumulant`)."""
    text = textwrap.dedent("""\
        name: green
        seed: 2
        grid: {case: case118}
        inertia: {profile: kuramoto}
        noise: {model: levy, sigma: 0.05, skewness: 1.0, kurtosis: 2.0, tau0: [1.0e-7]}
        sources: {nodes: [[69], [12]]}
        simulation: false
        theory: {green_functions: true}
        """)
    from gridnoise.figures import green_ratios
    from gridnoise.job import run_job
    from gridnoise.jobs import prepare_sweep

    path = tmp_path / "green.yaml"
    path.write_text(text)
    _cfg, _t, _ctx, space, _tpl, _fn = prepare_sweep(path)
    p3, p4 = short_tau_prefactors(1.0, 2.0, 1e-7, 1.0)
    for k in range(space.size):
        job = space.job(k)
        out = run_job(job.params, job.seed, config_text=text)
        r = green_ratios(out)
        np.testing.assert_allclose(
            out.theory_skewness,
            p3 * r.ratio3,
            rtol=2e-3,
            atol=1e-3 * p3 * float(abs(r.ratio3).max()),
        )
        np.testing.assert_allclose(
            out.theory_kurtosis,
            p4 * r.ratio4,
            rtol=2e-3,
            atol=1e-3 * p4 * float(abs(r.ratio4).max()),
        )
