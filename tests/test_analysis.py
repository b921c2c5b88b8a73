"""The analysis layer on synthetic contract datasets whose truth is known.

`synthetic_dataset` builds a store of the sweep contract on a small lattice: for a single
source the standardized cumulants are exactly a_p e^(−hops/ℓ_p), and the simulated values
are that truth plus Gaussian errors of the stated standard errors.
"""

import doctest
import importlib.metadata
import os

import dask
import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import lfilter

import gridnoise.analysis as ga
from gridnoise.analysis import (
    _correlation,
    _decay,
    agreement,
    berry_esseen,
    correlation_time,
    distance_decay,
    fit_exponential_decay,
    injected_cumulants,
    synthetic_dataset,
)

A3, A4 = -0.5, 2.0


@pytest.fixture(scope="module")
def ds():
    return synthetic_dataset(skewness=A3, kurtosis=A4, samples=2e5, seed=3)


# --- exponential fit -------------------------------------------------------------------


def test_exponential_fit_recovers_exact_parameters():
    r = np.arange(10.0)
    fit = fit_exponential_decay(r, 0.8 * np.exp(-r / 1.7) + 0.03)
    assert fit["decay_length"] == pytest.approx(1.7, rel=1e-6)
    assert fit["amplitude"] == pytest.approx(0.8, rel=1e-6)
    assert fit["offset"] == pytest.approx(0.03, abs=1e-8)
    assert fit["decay_length_ci_low"] == pytest.approx(1.7, rel=1e-5)
    no_offset = fit_exponential_decay(r, 0.8 * np.exp(-r / 1.7), offset=False)
    assert no_offset["decay_length"] == pytest.approx(1.7, rel=1e-6)


def test_flat_curve_has_infinite_decay_length_and_open_interval():
    r = np.arange(6.0)
    for y in (np.full(6, 0.4), 0.4 + 0.01 * r):  # constant, or growing: no decay
        fit = fit_exponential_decay(r, y)
        assert fit["decay_length"] == np.inf
        assert fit["decay_length_ci_low"] == 0.0
        assert fit["decay_length_ci_high"] == np.inf
    # a barely decaying curve: finite ℓ, but the interval is open above
    fit = fit_exponential_decay(r, 0.4 + 1e-3 * np.sin(r))
    assert fit["decay_length"] > 100 and fit["decay_length_ci_high"] == np.inf


def test_too_few_points_give_nan():
    fit = fit_exponential_decay([0.0, 1.0, np.nan], [1.0, 0.5, 0.2])
    assert np.isnan(fit["decay_length"])


# --- distance decay --------------------------------------------------------------------


def test_theory_decay_length_is_exact(ds):
    dd = distance_decay(ds, source="theory").sel(n_sources=1, tau0=0.05)
    # synthetic truth: ℓ3 = 1.5, ℓ4 = 1.0 hops at the shortest τ0
    np.testing.assert_allclose(dd.decay_length.sel(statistic="skewness"), 1.5, rtol=1e-4)
    np.testing.assert_allclose(dd.decay_length.sel(statistic="kurtosis"), 1.0, rtol=1e-4)
    # M = 1, bin means of |x| / |a_p| are exactly e^(−r/ℓ)
    curve = dd.value.sel(statistic="skewness", inertia="homogeneous")
    np.testing.assert_allclose(curve, np.exp(-curve.distance / 1.5), rtol=1e-12)
    assert dd.attrs["normalized_statistics"] == ["skewness", "kurtosis"]


def test_long_tau0_does_not_decay(ds):
    dd = distance_decay(ds, source="theory").sel(n_sources=1)
    short = dd.decay_length.sel(tau0=0.05)
    long = dd.decay_length.sel(tau0=5.0)
    assert bool((long > 50 * short).all())


def test_simulated_decay_length_interval_covers_truth(ds):
    dd = distance_decay(ds).sel(n_sources=1, tau0=0.05)
    for stat, truth in (("skewness", 1.5), ("kurtosis", 1.0)):
        d = dd.sel(statistic=stat)
        assert bool((d.decay_length_ci_low <= truth).all()), stat
        assert bool((d.decay_length_ci_high >= truth).all()), stat
        assert bool((d.decay_length_ci_high < 2 * truth).all()), "interval should be informative"


def test_decay_interval_coverage_over_independent_datasets():
    # 20 independent synthetic stores: the 95 % interval should cover ℓ = 1.5 in about 19;
    # P(fewer than 15 | p = 0.95) ≈ 0.3 %.
    covered = 0
    for seed in range(20):
        ds = synthetic_dataset(
            shape=(5, 6),
            n_sources=(1,),
            inertia=("h",),
            tau0=(0.05,),
            placements=6,
            samples=2e5,
            seed=100 + seed,
        )
        d = distance_decay(ds, variable="skewness").isel(
            statistic=0, inertia=0, tau0=0, n_sources=0
        )
        covered += float(d.decay_length_ci_low) <= 1.5 <= float(d.decay_length_ci_high)
    assert covered >= 15


def test_bootstrap_interval_covers_truth():
    ds = synthetic_dataset(
        n_sources=(1,), inertia=("h",), tau0=(0.05,), placements=4, samples=2e5, seed=5
    )
    d = distance_decay(ds, variable="skewness", bootstrap=40).isel(
        statistic=0, inertia=0, tau0=0, n_sources=0
    )
    assert d.attrs["ci_method"] == "bootstrap"
    assert float(d.decay_length_ci_low) <= 1.5 <= float(d.decay_length_ci_high)


def test_resistance_metric(ds):
    dd = distance_decay(ds, metric="resistance", source="theory", bins=8)
    assert dd.sizes["distance"] == 8
    assert dd.distance.attrs["units"] == "1"  # pu impedance: dimensionless
    ell = dd.decay_length.sel(n_sources=1, tau0=0.05)
    assert bool(np.isfinite(ell).all()) and bool((ell > 0).all())
    with pytest.raises(KeyError, match="resistance_distance"):
        distance_decay(ds.drop_vars("resistance_distance"), metric="resistance")


def test_bad_choices_name_the_allowed_values(ds):
    with pytest.raises(ValueError, match="'hops', 'resistance'"):
        distance_decay(ds, metric="euclid")
    with pytest.raises(ValueError, match="'simulation', 'theory'"):
        distance_decay(ds, source="both")
    with pytest.raises(ValueError, match="'all', 'source', 'nonsource'"):
        berry_esseen(ds, node_class="far")


def test_unfinished_jobs_are_left_out():
    ds = synthetic_dataset(not_done=5, failed=3, seed=1)
    ok = ds.done & ~ds.failed
    dd = distance_decay(ds)
    expected = (ok * ds.distance.notnull().sum("node")).sum("placement")  # nodes per job
    got = dd.n_points.sum("distance").sel(statistic="skewness", drop=True)
    xr.testing.assert_equal(got.astype(int), expected.astype(int).transpose(*got.dims))


@pytest.mark.parametrize("simulation", [True, False], ids=["simulation", "theory-only"])
def test_dask_backed_equals_in_memory(tmp_path, simulation):
    ds = synthetic_dataset(
        shape=(3, 4), n_sources=(1, 2, 4), simulation=simulation, not_done=3, seed=8
    )
    ds.chunk({"tau0": 1}).to_zarr(tmp_path / "s.zarr")
    lazy = xr.open_zarr(tmp_path / "s.zarr")
    assert lazy.theory_skewness.chunks is not None  # theory-only stores have no skewness
    # synchronous scheduler: a warning raised inside a dask task is an error here too
    with dask.config.set(scheduler="synchronous"):
        kwargs = {} if simulation else {"source": "theory", "metric": "resistance"}
        xr.testing.assert_allclose(distance_decay(lazy, **kwargs), distance_decay(ds, **kwargs))
        xr.testing.assert_allclose(berry_esseen(lazy), berry_esseen(ds))
        if simulation:
            lazy_ag = agreement(lazy)
            assert lazy_ag.z.chunks is not None, "agreement should stay lazy"
            xr.testing.assert_allclose(lazy_ag.compute(), agreement(ds))


# --- injected cumulants ----------------------------------------------------------------


def test_injected_cumulants_order_of_lookup(ds):
    a3, a4 = injected_cumulants(ds)
    assert (float(a3), float(a4), a3.attrs["origin"]) == (A3, A4, "config")
    with_attrs = ds.assign_attrs(noise_skewness_target=-0.3, noise_kurtosis_target=1.0)
    a3, a4 = injected_cumulants(with_attrs)
    assert (float(a3), float(a4), a4.attrs["origin"]) == (-0.3, 1.0, "attrs")
    measured = ds.drop_attrs()
    a3, a4 = injected_cumulants(measured)
    assert a3.attrs["origin"] == "measured"
    # measured a3 over 48 jobs with stderr sqrt(6/2e5) each
    np.testing.assert_allclose(a3, A3, atol=5 * np.sqrt(6 / 2e5 / 12))
    a3, _ = injected_cumulants(measured.drop_vars(["noise_skewness", "noise_kurtosis"]))
    assert a3.attrs["origin"] == "unknown" and np.isnan(a3)
    unnormalized = distance_decay(measured.drop_vars(["noise_skewness", "noise_kurtosis"]))
    assert unnormalized.attrs["normalized_statistics"] == []


def test_tolerates_contract_variants(ds):
    # measured noise cumulants per node (at the sources), no done/failed masks, no config
    variant = ds.drop_vars(["done", "failed"]).drop_attrs(deep=False)
    noise = variant.noise_skewness.expand_dims(node=ds.node).where(ds.is_source)
    variant = variant.assign(noise_skewness=noise.transpose(*ds.skewness.dims))
    a3, _ = injected_cumulants(variant)
    assert a3.attrs["origin"] == "measured" and set(a3.dims) == {"inertia", "tau0"}
    np.testing.assert_allclose(a3, A3, atol=5 * np.sqrt(6 / 2e5))
    dd = distance_decay(variant).sel(n_sources=1, tau0=0.05, statistic="skewness")
    np.testing.assert_allclose(dd.decay_length, 1.5, rtol=0.1)
    assert bool(berry_esseen(variant).slope.notnull().all())


# --- Berry–Esseen ----------------------------------------------------------------------


def _power_law(ds):
    m = ds.n_sources.astype(float)
    sign = np.sign(ds.theory_skewness)
    return ds.assign(
        skewness=(sign * abs(A3) * m**-0.5).where(ds.done),
        kurtosis=(A4 / m + 0 * ds.kurtosis),
        theory_skewness=sign * abs(A3) * m**-0.5,
        theory_kurtosis=A4 / m + 0 * ds.theory_kurtosis,
    )


def test_exact_power_laws_give_exact_slopes(ds):
    be = berry_esseen(_power_law(ds))
    for stat, slope in (("skewness", -0.5), ("kurtosis", -1.0)):
        s = be.sel(statistic=stat)
        np.testing.assert_allclose(s.slope, slope, atol=1e-10)
        np.testing.assert_allclose(s.slope_ci_high - s.slope_ci_low, 0.0, atol=1e-8)
        assert float(be.reference_slope.sel(statistic=stat)) == slope


def test_median_is_robust_to_nodes_near_a_sign_change_of_g1(ds):
    # at finite τ0 a node near a sign change of G1 carries a huge standardized cumulant
    # (Sec. IV); one such node per single-source job must not move the typical-node slope,
    # while it drags the mean over nodes
    exact = _power_law(ds)
    spike = xr.zeros_like(exact.kurtosis).where(
        (exact.n_sources != 1) | (exact.node != exact.node[0]), 1000.0 * A4
    )
    spiked = exact.assign(theory_kurtosis=exact.theory_kurtosis + spike.fillna(0.0))
    median = berry_esseen(spiked).sel(source="theory", statistic="kurtosis")
    np.testing.assert_allclose(median.slope, -1.0, atol=1e-10)
    mean = berry_esseen(spiked, average="mean").sel(source="theory", statistic="kurtosis")
    assert bool((mean.slope < -1.5).all())
    plain = spiked.theory_kurtosis.mean(("placement", "node"))
    np.testing.assert_allclose(mean.value, abs(plain).transpose(*mean.value.dims))
    with pytest.raises(ValueError, match="average"):
        berry_esseen(ds, average="mode")


def test_participation_slopes_in_long_tau0_theory():
    # with ℓ = ∞ the synthetic theory is the long-τ0 limit: kurtosis = a4 / P exactly
    ds = synthetic_dataset(decay_length=np.inf, n_sources=(1, 2, 4, 8, 16), seed=2)
    be = berry_esseen(ds).sel(source="theory", statistic="kurtosis")
    np.testing.assert_allclose(be.participation_slope, -1.0, atol=2e-3)
    p = ga.participation_number(ds)
    np.testing.assert_allclose(p.sel(n_sources=1), 1.0, rtol=1e-12)
    assert bool((p <= p.n_sources * (1 + 1e-12)).all()) and bool((p >= 1 - 1e-12).all())


def test_node_classes_average_the_right_nodes(ds):
    marked = ds.assign(skewness=xr.where(ds.is_source, 1.0, 0.1) + 0 * ds.skewness)
    src = berry_esseen(marked, node_class="source").sel(source="simulation", statistic="skewness")
    non = berry_esseen(marked, node_class="nonsource").sel(
        source="simulation", statistic="skewness"
    )
    np.testing.assert_allclose(src.value, 1.0)
    np.testing.assert_allclose(non.value, 0.1)
    n_src = berry_esseen(marked, node_class="source").n_points.sel(
        source="theory", statistic="kurtosis"
    )
    expected = ds.is_source.sum(("placement", "node"))
    np.testing.assert_array_equal(n_src.isel(inertia=0, tau0=0), expected)


def test_single_n_sources_gives_nan_slopes(ds):
    be = berry_esseen(ds.isel(n_sources=[0]))
    assert bool(be.slope.isnull().all())


# --- agreement -------------------------------------------------------------------------


def test_consistent_data_fall_within_two_sigma(ds):
    ag = agreement(ds)
    n = int(ag.n_points.sum())
    frac = float((ag.fraction_within * ag.n_points).sum()) / n
    p = 0.9545  # P(|z| < 2) for a standard normal
    assert abs(frac - p) < 4 * np.sqrt(p * (1 - p) / n)
    # each mean z is over 240 standard normal values
    assert bool((abs(ag.z_mean) < 4 / np.sqrt(ag.n_points)).all())


def test_inconsistent_data_are_flagged(ds):
    biased = ds.assign(theory_skewness=ds.theory_skewness + 5 * ds.skewness_stderr.fillna(0.0))
    ag = agreement(biased, variable="skewness")
    assert float(ag.fraction_within.max()) < 0.1


def test_agreement_counts_only_done_jobs():
    ds = synthetic_dataset(not_done=4, seed=4)
    ag = agreement(ds)
    expected = (ds.done.sum(("n_sources", "placement")) * ds.sizes["node"]).transpose(
        "inertia", "tau0"
    )
    np.testing.assert_array_equal(ag.n_points.sel(statistic="variance"), expected)


def test_theory_only_store_has_nan_simulation_curves():
    ds = synthetic_dataset(simulation=False)
    be = berry_esseen(ds)
    assert bool(be.value.sel(source="simulation").isnull().all())
    assert bool(be.value.sel(source="theory").notnull().all())
    assert "skewness" not in ds  # a theory-only store has no simulation variables
    with pytest.raises(KeyError, match="has simulation, theory and stderr variables"):
        agreement(ds)


# --- correlation time ------------------------------------------------------------------


def _ou(tau0, dt, n, m, seed):
    """m stationary OU series, sampled exactly: AR(1) with φ = exp(−dt/τ0)."""
    rng = np.random.default_rng(seed)
    phi = np.exp(-dt / tau0)
    x0 = rng.standard_normal((m, 1))
    return lfilter(
        [np.sqrt(1 - phi**2)], [1, -phi], rng.standard_normal((m, n)), axis=-1, zi=phi * x0
    )[0]


@pytest.fixture(scope="module")
def ou():
    return _ou(tau0=2.0, dt=0.1, n=2**15, m=32, seed=11)


def test_correlator_is_exponential_for_ou(ou):
    res = correlation_time(ou, 0.1)
    c = res.correlator.mean("series_0")
    lags = res.lag.values
    # C(t) of an OU process is e^(−t/τ0); the ensemble mean is within its standard error
    se = res.correlator.std("series_0") / np.sqrt(ou.shape[0])
    near = lags <= 6.0
    assert bool((abs(c - np.exp(-lags / 2.0))[near] < 4 * se[near] + 1e-3).all())
    assert res.lag.attrs["units"] == "s"


def test_fitted_tau0_of_ou_within_estimator_spread(ou):
    res = correlation_time(ou, 0.1)
    tau = res.tau0_fit.values
    se = tau.std(ddof=1) / np.sqrt(tau.size)
    assert abs(tau.mean() - 2.0) < 4 * se
    # the spread is of the order of the asymptotic τ0 √(2τ0/T) of an AR(1) estimate
    assert tau.std(ddof=1) < 3 * 2.0 * np.sqrt(2 * 2.0 / (ou.shape[1] * 0.1))
    np.testing.assert_array_equal(res.tau0, res.tau0_fit)


def test_integral_tau0_of_ou(ou):
    res = correlation_time(ou, 0.1, method="integral")
    tau = res.tau0.values
    se = tau.std(ddof=1) / np.sqrt(tau.size)
    # stopping at the first zero of a noisy C adds a small positive bias (documented)
    assert -4 * se < tau.mean() - 2.0 < 4 * se + 0.1 * 2.0


def test_gaps_and_time_coordinate(ou):
    x = ou[0].copy()
    full = float(correlation_time(x, 0.1).tau0)
    x[1000:1500] = np.nan
    x[20000:20100] = np.nan
    time = np.datetime64("2022-03-18T00:00") + np.arange(x.size) * np.timedelta64(100, "ms")
    da = xr.DataArray(x, dims="time", coords={"time": time})
    res = correlation_time(da)
    assert res.attrs["dt"] == pytest.approx(0.1)
    assert float(res.tau0) == pytest.approx(full, rel=0.1)
    with pytest.raises(ValueError, match="dt is needed"):
        correlation_time(xr.DataArray(x, dims="time"))
    with pytest.raises(ValueError, match="'fit', 'integral'"):
        correlation_time(x, 0.1, method="peak")


@settings(max_examples=15, deadline=None)
@given(scale=st.floats(1e-3, 1e3) | st.floats(-1e3, -1e-3), shift=st.floats(-1e4, 1e4))
def test_correlator_is_invariant_under_affine_maps(scale, shift):
    x = _ou(tau0=1.0, dt=0.2, n=2048, m=1, seed=0)[0]
    a = correlation_time(x, 0.2)
    b = correlation_time(scale * x + shift, 0.2)
    np.testing.assert_allclose(b.correlator, a.correlator, atol=1e-9)


def _pv_series_installed() -> bool:
    """The measured series ship as package data of ``pvanalytics`` (the ``examples`` extra)."""
    try:
        importlib.metadata.distribution("pvanalytics")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


# skipped without the examples extra, except in CI (.ci/run installs it): there it must run
@pytest.mark.skipif(
    not _pv_series_installed() and os.environ.get("CI") != "true",
    reason="needs the examples extra: pip install -e '.[examples]'",
)
def test_measured_pv_feed_in_is_in_the_long_correlation_time_regime():
    series = ga.feed_in_example()
    windows = ga.production_windows(series, start="09:00", hours=6.0)
    assert windows.sizes["day"] == 2
    res = correlation_time(windows, dim="time")
    # the Supplement: minutes, far above the sub-second time scales of the grid
    assert bool((res.tau0 > 60.0).all())
    assert bool((res.tau0_integral > 60.0).all())


def test_doctests():
    for module in (_correlation, _decay):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert result.attempted > 0 and result.failed == 0, module.__name__
