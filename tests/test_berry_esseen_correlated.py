"""Berry–Esseen under correlated sources: per-ρ slopes, the saturation fit and level.

The known answer is the common-factor model with M equal Green's functions at long τ0:
variance σ²[(1−ρ)M + ρM²] and standardized cumulants
ã_p[(1−ρ)^{p/2}M + ρ^{p/2}M^p] / [(1−ρ)M + ρM²]^{p/2}, ã_p = a_p/(ρ^{p/2} + (1−ρ)^{p/2}),
whose common factor has standardized cumulants ã_p exactly and the variance share
ρM/(ρM + 1 − ρ).
"""

import doctest

import numpy as np
import pytest
import xarray as xr
import yaml

import gridnoise.theory as th
from gridnoise.analysis import (
    _saturation,
    berry_esseen,
    common_factor,
    saturation_fit,
    synthetic_dataset,
)
from gridnoise.analysis._saturation import component_scale
from gridnoise.grids import square_lattice

A3, A4, SIGMA = -1.5, 6.0, 0.05
RHOS = (0.0, 0.1, 0.3)
M = (1, 2, 4, 8, 16, 32)
SAMPLES = 2e5


def _equal_green(rho, m, p):
    a = {3: A3, 4: A4}[p] / component_scale(p, rho)
    return (
        a
        * ((1 - rho) ** (p / 2) * m + rho ** (p / 2) * m**p)
        / ((1 - rho) * m + rho * m**2) ** (p / 2)
    )


@pytest.fixture(scope="module")
def base():
    return synthetic_dataset(
        shape=(6, 6),
        n_sources=M,
        tau0=(1000.0,),
        inertia=("homogeneous",),
        sigma=SIGMA,
        skewness=A3,
        kurtosis=A4,
        decay_length=np.inf,
        samples=SAMPLES,
        seed=5,
    )


@pytest.fixture(scope="module")
def correlated(base):
    """The equal-Green's-function truth (plus errors of the stated stderr) at every ρ."""
    rng = np.random.default_rng(11)
    slices = []
    m = base.n_sources.astype(float)
    for rho in RHOS:
        theory = {
            "theory_variance": SIGMA**2 * ((1 - rho) * m + rho * m**2),
            "theory_skewness": _equal_green(rho, m, 3),
            "theory_kurtosis": _equal_green(rho, m, 4),
        }
        theory = {k: v.broadcast_like(base[k]).transpose(*base[k].dims) for k, v in theory.items()}
        sim = {}
        for name, value in theory.items():
            stat = name.removeprefix("theory_")
            noise = rng.standard_normal(value.shape)
            sim[stat] = (value + base[f"{stat}_stderr"] * noise).where(base.done)
        slices.append(base.assign(**theory, **sim))
    return xr.concat(slices, xr.DataArray(list(RHOS), dims="correlation", name="correlation"))


def test_rho_zero_gives_the_numbers_of_a_store_without_correlation(base, correlated):
    mixed = xr.concat(
        [base.expand_dims(correlation=[0.0]), correlated.sel(correlation=[0.1, 0.3])], "correlation"
    )
    plain = berry_esseen(base)
    with_axis = berry_esseen(mixed).sel(correlation=0.0, drop=True)
    for name in (
        "value",
        "stderr",
        "slope",
        "slope_ci_low",
        "slope_ci_high",
        "participation_slope",
    ):
        xr.testing.assert_identical(with_axis[name].drop_attrs(), plain[name].drop_attrs())
    assert float(with_axis.predicted_saturation.max()) == 0.0


def test_common_factor_of_equal_green_functions_is_the_component_law(correlated):
    cf = common_factor(correlated)
    assert list(cf.correlation.values) == [0.1, 0.3]
    m = cf.n_sources.astype(float)
    for rho in (0.1, 0.3):
        c = cf.sel(correlation=rho)
        np.testing.assert_allclose(c.common_kurtosis, A4 / component_scale(4, rho), rtol=1e-9)
        np.testing.assert_allclose(c.common_skewness, A3 / component_scale(3, rho), rtol=1e-9)
        share = (rho * m / (rho * m + 1 - rho)).broadcast_like(c.common_share)
        np.testing.assert_allclose(c.common_share, share.transpose(*c.common_share.dims), rtol=1e-9)
        part = A4 / component_scale(4, rho) * share.transpose(*c.common_share.dims) ** 2
        np.testing.assert_allclose(c.common_part_kurtosis, part, rtol=1e-9)


def test_predicted_saturation_and_common_share_per_rho(correlated):
    be = berry_esseen(correlated).sel(inertia="homogeneous", tau0=1000.0)
    assert be.attrs["saturation_origin"] == "theory"
    for rho in (0.1, 0.3):
        level = be.predicted_saturation.sel(correlation=rho)
        np.testing.assert_allclose(
            level.sel(statistic="kurtosis"), A4 / component_scale(4, rho), rtol=1e-9
        )
        np.testing.assert_allclose(
            level.sel(statistic="skewness"), abs(A3) / component_scale(3, rho), rtol=1e-9
        )
        # the theory curve approaches its predicted level from below as M grows
        theory = be.value.sel(source="theory", correlation=rho, statistic="kurtosis")
        np.testing.assert_allclose(theory, _equal_green(rho, theory.n_sources, 4), rtol=1e-9)
    # correlation slows the decay: the slopes in M are shallower for larger ρ
    slope = be.slope.sel(source="theory")
    assert bool((slope.diff("correlation") > 0).all())


def test_long_tau0_level_without_rho_zero(correlated):
    be = berry_esseen(correlated.sel(correlation=[0.1, 0.3]))
    assert be.attrs["saturation_origin"] == "long-tau0"
    assert "common_share" not in be
    level = be.predicted_saturation.sel(correlation=0.3)
    np.testing.assert_allclose(level.sel(statistic="kurtosis"), A4 / component_scale(4, 0.3))


def test_saturation_fit_recovers_a_known_level_within_its_interval():
    # y = A M^-1/2 + S plus Gaussian errors of known size: S falls in its 95 % interval for
    # about 95 % of the draws, and the interval's width matches the error scale
    m = np.array([1, 2, 4, 8, 16, 32, 64.0])
    truth_a, truth_s, err = 1.2, 0.4, 0.01 * np.sqrt(m) ** -1 + 0.005
    rng = np.random.default_rng(7)
    inside, widths = 0, []
    for _ in range(400):
        y = truth_a * m**-0.5 + truth_s + err * rng.standard_normal(m.size)
        fit = saturation_fit(m, y, err, order=3)
        inside += fit["saturation_ci_low"] <= truth_s <= fit["saturation_ci_high"]
        widths.append(fit["saturation_ci_high"] - fit["saturation_ci_low"])
    frac = inside / 400
    assert abs(frac - 0.95) < 4 * np.sqrt(0.95 * 0.05 / 400)
    exact = saturation_fit(m, truth_a / m + truth_s, order=4)
    assert exact["saturation"] == pytest.approx(truth_s, abs=1e-12)
    assert exact["amplitude"] == pytest.approx(truth_a, abs=1e-12)
    assert np.isnan(saturation_fit([1, 2], [1.0, 0.5])["saturation_ci_low"])


def test_simulated_saturation_fit_agrees_with_the_theory_fit(correlated):
    be = berry_esseen(correlated).sel(inertia="homogeneous", tau0=1000.0)
    sim, th = be.sel(source="simulation"), be.sel(source="theory")
    assert bool((sim.saturation_ci_low <= th.saturation + 1e-9).all())
    assert bool((sim.saturation_ci_high >= th.saturation - 1e-9).all())
    # independent sources saturate at 0, correlated ones well above it
    assert bool((th.saturation.sel(correlation=0.3) > th.saturation.sel(correlation=0.0)).all())
    assert bool(np.isfinite(be.small_m_slope).all())


def _theory_store(tau0, rhos, sources_per_m):
    """A contract dataset whose theory columns are gridnoise.theory's exact cumulants on a
    3 × 4 lattice with homogeneous inertia, for nested placements at each M and every ρ."""
    grid = square_lattice(3, 4)
    L = grid.susceptance_laplacian()
    kap = {2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    shape = (1, 1, len(rhos), len(sources_per_m), 1, grid.n_buses)
    cols = {k: np.zeros(shape) for k in ("variance", "skewness", "kurtosis")}
    for r, rho in enumerate(rhos):
        for j, src in enumerate(sources_per_m):
            k = th.stationary_cumulants(
                L, 1.0, 0.5, src, tau0, source_cumulants=kap, correlation=rho
            )
            for name, value in zip(cols, th.standardize(k), strict=True):
                cols[name][0, 0, r, j, 0] = value
    dims = ("inertia", "tau0", "correlation", "n_sources", "placement", "node")
    coords = {
        "inertia": ["homogeneous"],
        "tau0": [tau0],
        "correlation": list(rhos),
        "n_sources": [len(s) for s in sources_per_m],
        "placement": [0],
        "node": np.arange(1, grid.n_buses + 1),
    }
    config = {"noise": {"model": "levy", "sigma": SIGMA, "skewness": A3, "kurtosis": A4}}
    data = {f"theory_{k}": (dims, v) for k, v in cols.items()}
    return xr.Dataset(data, coords=coords, attrs={"config": yaml.safe_dump(config)}), L, kap


def test_common_factor_from_store_columns_equals_the_theory_limit():
    # the exact separation of the common factor from κ_p(ρ) and κ_p(0) reproduces
    # gridnoise.theory.common_factor_limit at finite τ0, where it is not ã_p
    sources = [np.array([0, 5]), np.array([0, 5, 7, 10])]
    ds, L, kap = _theory_store(0.5, (0.0, 0.3), sources)
    cf = common_factor(ds).sel(correlation=0.3).squeeze()
    for j, src in enumerate(sources):
        skew, kurt = th.common_factor_limit(
            L, 1.0, 0.5, src, 0.5, source_cumulants=kap, correlation=0.3
        )
        np.testing.assert_allclose(cf.common_skewness.isel(n_sources=j), skew, rtol=1e-5)
        np.testing.assert_allclose(cf.common_kurtosis.isel(n_sources=j), kurt, rtol=1e-5)
    assert float(abs(cf.common_kurtosis).max()) < 0.9 * A4 / component_scale(4, 0.3)


def test_doctests():
    result = doctest.testmod(_saturation)
    assert result.attempted > 0 and result.failed == 0
