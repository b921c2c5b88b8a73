"""The common-mode-corrected estimator: exact on node signals proportional to the realised
noise, jackknife errors that vanish there, and on a real long-τ0 sweep a spread across
nodes within its error bars and well below the raw estimator's."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import xarray as xr

from gridnoise.analysis import corrected_cumulants
from gridnoise.statistics import (
    MomentAccumulator,
    common_mode_corrected,
    leave_one_out,
    realised_standardized,
)

#: Injected κ2, κ3, κ4 (pu^p): a3 = 1.5, a4 = 4 at σ = 0.1.
TARGET = {2: 0.01, 3: 1.5 * 0.1**3, 4: 4.0 * 0.1**4}


def _skewed(rng, shape) -> np.ndarray:
    """Centred gamma samples (a3 = 2/√k, a4 = 6/k with k = 2), scaled to σ = 0.1."""
    return 0.1 * (rng.gamma(2.0, 1.0, shape) - 2.0) / np.sqrt(2.0)


def test_nodes_proportional_to_one_source_get_the_injected_cumulants_exactly():
    """x_i = G1(s, i) δP_s: each node's sample cumulants are the realised noise's, so the
    corrected value is the injected a_p · sign(G1)^p at every node, error zero."""
    rng = np.random.default_rng(3)
    noise = _skewed(rng, (4000, 1, 6))  # (samples, M, R)
    g = np.array([[0.5, -2.0, 1.0, -0.1]])  # (M, N) pu^-1
    nodes = np.einsum("sn,tsr->tnr", g, noise)
    est = common_mode_corrected(
        MomentAccumulator.from_block(nodes), MomentAccumulator.from_block(noise), g, TARGET
    )
    assert np.allclose(est["corrected_skewness"], 1.5 * np.sign(g[0]), rtol=1e-9)
    assert np.allclose(est["corrected_kurtosis"], 4.0, rtol=1e-9)
    assert np.all(est["corrected_skewness_stderr"] < 1e-9)
    assert np.all(est["corrected_kurtosis_stderr"] < 1e-9)
    raw3, _ = MomentAccumulator.from_block(nodes).reduce(1).standardized()
    assert np.all(np.abs(np.abs(raw3) - 1.5) > 0.05)  # the raw ones miss by the realised error


def test_with_two_sources_a_node_driven_by_one_follows_that_source():
    rng = np.random.default_rng(4)
    noise = _skewed(rng, (3000, 2, 5))
    g = np.array([[1.0, 0.0, 2.0], [0.0, -1.0, 0.0]])
    nodes = np.einsum("sn,tsr->tnr", g, noise)
    est = common_mode_corrected(
        MomentAccumulator.from_block(nodes), MomentAccumulator.from_block(noise), g, TARGET
    )
    assert np.allclose(est["corrected_skewness"], [1.5, -1.5, 1.5], rtol=1e-9)
    assert np.allclose(est["corrected_kurtosis"], 4.0, rtol=1e-9)


def test_realised_standardized_sums_independent_sources():
    """Two equal sources at equal response: ρ3 = a3/√2, ρ4 = a4/2 (Berry–Esseen at M = 2)."""
    rho3, rho4 = realised_standardized(np.ones((2, 1)), TARGET)
    assert rho3[0] == pytest.approx(1.5 / np.sqrt(2)) and rho4[0] == pytest.approx(2.0)


def test_leave_one_out_pools_all_but_one_realisation():
    rng = np.random.default_rng(5)
    x = rng.standard_normal((200, 3, 4))
    loo = leave_one_out(MomentAccumulator.from_block(x), axis=1)
    direct = MomentAccumulator.from_block(np.delete(x, 2, axis=2).transpose(0, 2, 1).reshape(-1, 3))
    assert np.allclose(loo.m4[:, 2], direct.m4) and np.allclose(loo.mean[:, 2], direct.mean)


def test_jackknife_error_of_independent_node_noise_matches_the_spread():
    """Nodes not tied to the noise: the corrected estimator is the raw one times a factor
    near 1, and its jackknife error predicts the spread over independent repeats."""
    rng = np.random.default_rng(6)
    g = np.array([[1.0]])
    repeats = []
    errors = []
    for _ in range(40):
        nodes = _skewed(rng, (2000, 1, 8))
        noise = _skewed(rng, (20000, 1, 8))
        est = common_mode_corrected(
            MomentAccumulator.from_block(nodes), MomentAccumulator.from_block(noise), g, TARGET
        )
        repeats.append(est["corrected_skewness"][0])
        errors.append(est["corrected_skewness_stderr"][0])
    spread, typical = np.std(repeats, ddof=1), np.sqrt(np.mean(np.square(errors)))
    # 40 repeats: the sample std is within ~±25% (2σ) of the truth
    assert 0.7 < typical / spread < 1.4


LONG_TAU0 = textwrap.dedent("""\
    name: long-tau0
    seed: 11
    grid: {case: case118}
    inertia: {profile: homogeneous, m: 1.0, d: 0.5}
    noise: {model: levy, sigma: 0.02, skewness: 1.5, kurtosis: 4.0, tau0: [100.0]}
    sources: {n_sources: [1], placements: 1}
    simulation: {dynamics: linear, dt: 0.05, duration: 3000.0, burn_in: 20.0, realisations: 8}
    """)


@pytest.mark.slow
def test_corrected_spread_across_nodes_at_long_tau0_is_within_its_error_bars(tmp_path):
    """case118, τ0 = 100 s (25x the 4 s amplitude decay time 2m/d), M = 1: the raw node
    skewness and kurtosis all carry the realised noise's error; the corrected ones match
    the theory within their standard errors (jackknife over realisations) at every node,
    far closer than the raw ones. Nodes where G1 nearly vanishes have large theory values
    (the dynamics dominate there) and large error bars, hence pulls, not raw distances."""
    from gridnoise.cli import main

    cfg = tmp_path / "long.yaml"
    cfg.write_text(LONG_TAU0)
    store = tmp_path / "long.zarr"
    assert main(["run", str(cfg), "-o", str(store), "--workers", "1", "--no-progress"]) == 0
    ds = xr.open_zarr(store).isel(inertia=0, tau0=0, n_sources=0, placement=0).compute()
    corrected = corrected_cumulants(ds)
    for stat in ("skewness", "kurtosis"):
        theory = ds[f"theory_{stat}"]
        raw = np.abs(ds[stat] - theory)
        fixed = np.abs(corrected[stat] - theory)
        pull = (fixed / corrected[f"{stat}_stderr"]).values
        # within error bars: at (nearly) every node, and the median |pull| of a normal (0.67)
        # within the jackknife's uncertainty at R = 8
        assert np.mean(pull < 3.0) >= 0.95, (stat, np.mean(pull < 3.0))
        assert np.median(pull) < 1.2, (stat, np.median(pull))
        if stat == "skewness":  # this seed's realised a3 = 1.89 (injected 1.5): the shared
            # error gone, the typical node 3x closer to the theory than raw (measured 36x)
            assert float(fixed.median()) < float(raw.median()) / 3.0, (stat, fixed, raw)
        else:  # realised a4 = 3.74 (injected 4): the shared error is within the nodes' own
            assert float(fixed.median()) < float(corrected[f"{stat}_stderr"].median())
        assert ds[f"corrected_{stat}"].attrs["units"] == "1"
    assert ds.source_noise_skewness.sizes["source"] == 1
    assert float(ds.source_noise_skewness[0]) == pytest.approx(1.891, abs=1e-3)
