"""Correlated sources (issue #13): δP_s = √ρ C + √(1−ρ) I_s in noise, simulation and config.

- the simulated ensemble on case118 against the exact theory with ρ > 0 (z-scores as in
  ``tests/test_agreement.py``);
- the sample cross-correlation of two sources' simulated feed-in equals ρ within its
  error bar, and each source keeps the configured σ, a3, a4;
- unreachable (ρ, a3, a4) and other mistakes refused: one line naming the key, exit 2;
- ρ = 0 (the key absent) changes nothing: same streams, same fingerprint.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_cli import GOOD

from gridnoise.cli import main
from gridnoise.config import parse_config
from gridnoise.dynamics import SwingSystem, simulate
from gridnoise.dynamics._sampling import NoiseStream
from gridnoise.inertia import inertia_profile
from gridnoise.jobs import fingerprint
from gridnoise.noise import CommonFactorNoise, LevyNoise, component_scale
from gridnoise.theory import standardize, stationary_cumulants

A3, A4, SIGMA, RHO = -0.5, 2.0, 0.01, 0.3


@pytest.fixture(scope="module")
def case118(shipped_grid, operating_point):
    return shipped_grid("case118"), operating_point("case118")


@pytest.mark.parametrize("profile", ["homogeneous", "realistic"])
def test_simulated_correlated_sources_agree_with_exact_theory(case118, profile):
    """Three correlated sources, ρ = 0.3, τ0 = 1 s: |z| < 4 at a source, |median z| < 3."""
    grid, op = case118
    kw = {"m": 1.0, "d": 0.5} if profile == "homogeneous" else {}
    m, d = inertia_profile(grid, profile, **kw)
    system = SwingSystem.from_grid(grid, op.theta, m, d)
    sources = [int(s) for s in np.flatnonzero(grid.is_generator)[[3, 10, 20]]]
    noise = CommonFactorNoise.levy(RHO, sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=1.0)
    res = simulate(
        system, noise, sources, duration=60.0, burn_in=10.0, realisations=64,
        seed=[13, 1], dynamics="linear",
    )  # fmt: skip
    theory = standardize(
        stationary_cumulants(op.laplacian, m, d, sources, 1.0, noise.rates, correlation=RHO)
    )
    independent = standardize(stationary_cumulants(op.laplacian, m, d, sources, 1.0, noise.rates))
    for name, th, th0 in zip(
        ("variance", "skewness", "kurtosis"), theory, independent, strict=True
    ):
        z = (getattr(res, name) - th) / getattr(res, f"{name}_stderr")
        assert abs(z[sources[0]]) < 4, f"{name} at the source: z = {z[sources[0]]:.2f}"
        assert abs(np.median(z)) < 3, f"{name}, median over nodes: z = {np.median(z):.2f}"
        if name == "variance":  # the test can fail: independent sources' theory is far off
            z0 = (res.variance - th0) / res.variance_stderr
            assert abs(np.median(z0)) > 5, np.median(z0)


def _stream(noise, m: int, r: int, n: int, seed=(3, 9), dt=0.05):
    components = [noise.component] * m if isinstance(noise, CommonFactorNoise) else [noise] * m
    common = noise if isinstance(noise, CommonFactorNoise) else None
    stream = NoiseStream(components, np.random.SeedSequence(list(seed)), r, dt, 1, common=common)
    return stream.take(n)  # (n, M, R)


def test_sample_cross_correlation_of_two_sources_is_rho():
    """r(δP_1, δP_2) = ρ within 4 error bars: per realisation (independent) estimates,
    each over T = 250 τ0; the spread agrees with the OU effective sample size."""
    tau0, dt, r, n = 1.0, 0.05, 64, 5000
    noise = CommonFactorNoise.levy(RHO, sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=tau0)
    x = _stream(noise, 2, r, n, dt=dt)
    a, b = x[:, 0, :] - x[:, 0, :].mean(0), x[:, 1, :] - x[:, 1, :].mean(0)
    per_real = (a * b).sum(0) / np.sqrt((a * a).sum(0) * (b * b).sum(0))
    stderr = per_real.std(ddof=1) / np.sqrt(r)
    assert abs(per_real.mean() - RHO) < 4 * stderr, (per_real.mean(), stderr)
    # Gaussian-OU error bar: var r = (1 - rho^2)^2 / n_eff, n_eff = n (1 - phi^2)/(1 + phi^2)
    phi = np.exp(-dt / tau0)
    n_eff = n * (1 - phi**2) / (1 + phi**2)
    expected = (1 - RHO**2) / np.sqrt(n_eff)
    assert 0.5 < per_real.std(ddof=1) / expected < 2.0
    # the test can fail: independent sources are uncorrelated
    y = _stream(LevyNoise(sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=tau0), 2, r, n, dt=dt)
    a, b = y[:, 0, :] - y[:, 0, :].mean(0), y[:, 1, :] - y[:, 1, :].mean(0)
    assert abs(((a * b).sum(0) / np.sqrt((a * a).sum(0) * (b * b).sum(0))).mean()) < 0.05


def test_each_source_keeps_the_configured_sigma_a3_a4():
    """The components carry ã_p = a_p/(ρ^{p/2}+(1−ρ)^{p/2}); the mixture has σ, a3, a4."""
    noise = CommonFactorNoise.levy(RHO, sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=0.5)
    assert noise.component.skewness == pytest.approx(A3 / (RHO**1.5 + (1 - RHO) ** 1.5))
    assert noise.component.kurtosis == pytest.approx(A4 / (RHO**2 + (1 - RHO) ** 2))
    kap = noise.stationary_cumulants(0.01)
    assert kap[2] == pytest.approx(SIGMA**2, rel=1e-12)
    assert kap[3] / kap[2] ** 1.5 == pytest.approx(A3, rel=1e-12)
    assert kap[4] / kap[2] ** 2 == pytest.approx(A4, rel=1e-12)
    assert component_scale(2, 0.7) == 1.0
    x = _stream(noise, 3, 32, 20000, dt=0.05).reshape(20000, -1)
    x = x - x.mean(0)
    k2 = (x**2).mean()
    a3 = (x**3).mean() / k2**1.5
    assert np.sqrt(k2) == pytest.approx(SIGMA, rel=0.05)
    assert a3 == pytest.approx(A3, abs=0.15)


def test_unreachable_components_are_refused_naming_the_correlation():
    """a3 near the Cauchy-Schwarz bound: reachable alone, not once ρ raises ã3²/ã4."""
    LevyNoise(sigma=0.1, skewness=-1.33, kurtosis=2.0, tau0=1.0)
    with pytest.raises(ValueError, match="no Lévy-driven OU process reaches"):
        CommonFactorNoise.levy(0.3, sigma=0.1, skewness=-1.33, kurtosis=2.0, tau0=1.0)
    with pytest.raises(ValueError, match=r"correlation must lie in \(0, 1\)"):
        CommonFactorNoise(LevyNoise(sigma=0.1, skewness=0.0, kurtosis=0.0, tau0=1.0), 1.0)


def _config(sources: str, noise: str | None = None) -> str:
    text = GOOD.replace("sources: {n_sources: [1], placements: 1}", sources)
    if noise is not None:
        text = text.replace(
            "noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [0.5]}",
            noise,
        )
    return text


BAD = [
    (
        _config(
            "sources: {n_sources: [2], correlation: 0.3}",
            "noise: {model: levy, sigma: 0.05, skewness: -1.33, kurtosis: 2.0, tau0: [0.5]}",
        ),
        "sources.correlation: correlation 0.3 with skewness -1.33, kurtosis 2.0 needs",
    ),
    (_config("sources: {n_sources: [2], correlation: 1.0}"), "sources.correlation: 1.0 is outside"),
    (
        _config("sources: {n_sources: [2], correlation: [0.1, -0.2]}"),
        "sources.correlation: -0.2 is outside [0, 1)",
    ),
    (
        _config("sources: {n_sources: [2], correlation: [0.1, 0.1]}"),
        "sources.correlation: correlation values must be distinct",
    ),
    (
        _config(
            "sources: {n_sources: [2], correlation: 0.2}",
            "noise: {model: lognormal, sigma: 0.05, tau0: [0.5]}",
        ),
        "sources.correlation: needs noise model levy",
    ),
]


@pytest.mark.parametrize(
    "text, message", BAD, ids=["unreachable", "one", "negative", "twice", "ln"]
)
def test_a_correlation_mistake_is_one_line_exit_2_and_writes_nothing(
    tmp_path, capsys, text, message
):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    rc = main(
        ["run", str(cfg), "-o", str(tmp_path / "out.zarr"), "--workers", "1", "--no-progress"]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("gridnoise: error: "), err
    assert message in err[0], err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_the_console_script_refuses_unreachable_correlated_noise(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(BAD[0][0])
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[1]))
    p = subprocess.run(
        [sys.executable, "-m", "gridnoise", "run", str(cfg), "-o", str(tmp_path / "s.zarr")],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("gridnoise: error: ") and "Traceback" not in p.stderr
    assert "sources.correlation" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s.zarr").exists()


def test_without_the_key_the_fingerprint_and_the_streams_are_unchanged():
    """No key or ``correlation: 0``: today's fingerprint (main's, for this config) and no
    axis; ρ > 0 draws every I_s from the independent sources' streams, C from child M."""
    plain = parse_config(GOOD)
    zero = parse_config(_config("sources: {n_sources: [1], placements: 1, correlation: 0}"))
    assert fingerprint(plain) == fingerprint(zero) == "5e29891e46016eaf"  # main, 16396a1
    assert not plain.sources.correlation_axis and not zero.sources.correlation_axis
    assert parse_config(
        _config("sources: {n_sources: [1], correlation: [0]}")
    ).sources.correlation_axis
    noise = CommonFactorNoise.levy(RHO, sigma=SIGMA, skewness=A3, kurtosis=A4, tau0=1.0)
    mixed = _stream(noise, 3, 4, 500)
    alone = _stream(noise.component, 3, 4, 500)  # the same law, independent sources
    common = (mixed - np.sqrt(1 - RHO) * alone) / np.sqrt(RHO)
    np.testing.assert_allclose(common, common[:, :1, :].repeat(3, axis=1), atol=1e-12)
    assert np.std(common) > 0.5 * SIGMA  # C moves


def test_correlation_axis_reaches_the_dataset(tmp_path, capsys):
    """``correlation: [0, 0.4]``: the axis ``correlation`` after ``tau0``, the theory with ρ."""
    import xarray as xr

    text = _config("sources: {n_sources: [2], placements: 1, correlation: [0, 0.4]}")
    text = text.replace("simulation: {dt: 0.01, duration: 20.0, burn_in: 5.0, realisations: 4}",
                        "simulation: false")  # fmt: skip
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    out = tmp_path / "out.zarr"
    assert main(["run", str(cfg), "-o", str(out), "--workers", "1", "--no-progress"]) == 0
    ds = xr.open_zarr(out)
    assert list(ds.correlation.values) == [0.0, 0.4]
    dims = ds.theory_variance.dims
    assert dims.index("correlation") == dims.index("tau0") + 1
    k = ds.theory_kurtosis.isel(inertia=0, tau0=0, n_sources=0, placement=0)
    assert np.all(np.isfinite(k.values))
    # the sources are the same at both rho (placement does not depend on it) and rho raises
    # the kurtosis where the sources' responses add up
    src = ds.is_source.isel(n_sources=0, placement=0).values
    assert src.sum() == 2
    assert float(k.sel(correlation=0.4).mean()) > float(k.sel(correlation=0.0).mean())
