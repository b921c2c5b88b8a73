"""Streaming frequency and line-flow statistics against a brute-force replay (issue 12).

The ensemble kernel streams δf = θ̇/2π and δF per sample. The replay integrates the same
noise path (the job's ``NoiseStream``) one step at a time with :func:`propagate` (the same
kernel, so the same bits), forms the observables from the definitions in numpy (flows from
the case's line orientation, first-order θ̇ from the equation of motion with the held
noise), and reduces them in one pass: the streamed moments, exceedance fractions and
upcrossing counts must agree to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

from gridnoise.dynamics import SwingSystem, propagate, simulate
from gridnoise.dynamics._sampling import NoiseStream
from gridnoise.noise import LevyNoise
from gridnoise.statistics import MomentAccumulator

DT, DURATION, BURN, R = 0.01, 6.0, 1.0, 3
THRESHOLD = 5e-4  # Hz


def _system() -> SwingSystem:
    """Six nodes, mixed m = 0 / m > 0, inhomogeneous d, lines given against index order."""
    edges = [[1, 0], [1, 2], [3, 2], [0, 3], [4, 3], [5, 4], [2, 5]]
    b = [1.5, 1.0, 2.0, 0.8, 1.2, 1.1, 0.9]
    power = np.array([0.3, -0.2, 0.1, -0.4, 0.25, -0.05])
    return SwingSystem(
        edges=edges,
        susceptance=b,
        power=power,
        inertia=[1.0, 0.0, 0.5, 2.0, 0.0, 1.0],
        damping=[0.5, 0.8, 0.3, 1.0, 0.6, 0.4],
        theta0=_theta0(edges, b, power),
    )


def _theta0(edges, b, power):
    """Lossless power flow by Newton (small, well inside π/2)."""
    edges, b = np.asarray(edges), np.asarray(b)
    theta = np.zeros(len(power))
    for _ in range(50):
        diff = theta[edges[:, 0]] - theta[edges[:, 1]]
        flow = b * np.sin(diff)
        f = (
            power
            - np.bincount(edges[:, 0], flow, len(power))
            + np.bincount(edges[:, 1], flow, len(power))
        )
        jac = np.zeros((len(power), len(power)))
        for (i, j), w in zip(edges, b * np.cos(diff), strict=True):
            jac[i, i] += w
            jac[j, j] += w
            jac[i, j] -= w
            jac[j, i] -= w
        step = np.linalg.lstsq(jac, f, rcond=None)[0]
        theta += step
    return theta - theta.mean()


def _replay(system, noise, sources, seed, dynamics, scheme):
    n_steps, burn = round(DURATION / DT), round(BURN / DT)
    forcing = NoiseStream([noise] * len(sources), np.random.SeedSequence(seed), R, DT, 1).take(
        n_steps
    )
    d = np.zeros((system.n_nodes, R))
    w = np.zeros((system.n_nodes, R))
    i, j = system.edges.T
    linear = dynamics == "linear"
    freq, flow = [], []
    for k in range(n_steps):
        d, w = propagate(
            system,
            d,
            w,
            dt=DT,
            n_steps=1,
            sources=sources,
            forcing=forcing[k : k + 1],
            dynamics=dynamics,
            scheme=scheme,
        )
        if k + 1 <= burn:
            continue
        if linear:
            s = system.edge_weight[:, None] * (d[i] - d[j])
            p = np.zeros(system.n_nodes)
        else:
            s = system.susceptance[:, None] * (
                np.sin(system.edge_delta0[:, None] + d[i] - d[j])
                - np.sin(system.edge_delta0)[:, None]
            )
            p = (
                system.power
                - np.bincount(i, system.susceptance * np.sin(system.edge_delta0), system.n_nodes)
                + np.bincount(j, system.susceptance * np.sin(system.edge_delta0), system.n_nodes)
            )
        net = np.zeros_like(d)
        np.add.at(net, i, s)
        np.add.at(net, j, -s)
        net[sources] -= forcing[k]
        thdot = np.where(
            system.second_order[:, None], w, (p[:, None] - net) / system.damping[:, None]
        )
        freq.append(thdot / (2 * np.pi))
        flow.append(s)
    return np.array(freq), np.array(flow)


@pytest.mark.parametrize(
    ("dynamics", "scheme"), [("linear", "rk4"), ("nonlinear", "rk4"), ("nonlinear", "ros34pw2")]
)
def test_streamed_frequency_and_flow_statistics_equal_a_replay(dynamics, scheme):
    system = _system()
    noise = LevyNoise(sigma=0.05, skewness=1.0, kurtosis=3.0, tau0=0.2)
    sources = np.array([1, 3])
    seed = [4, 2]
    f0 = system.susceptance * np.sin(system.edge_delta0)
    # limits at the operating flows: about half of the samples exceed them
    limit = np.where([False, True, True, False, True, True, True], np.abs(f0), np.nan)
    res = simulate(
        system,
        noise,
        sources,
        dt=DT,
        duration=DURATION,
        burn_in=BURN,
        realisations=R,
        seed=seed,
        dynamics=dynamics,
        scheme=scheme,
        batch_length=100,
        observables=["frequency", "flow"],
        frequency_threshold=THRESHOLD,
        loading_limit=limit,
    )
    freq, flow = _replay(system, noise, sources, seed, dynamics, scheme)
    obs = res.observables
    for name, series in (("frequency", freq), ("flow", flow)):
        acc = MomentAccumulator.from_block(series, axis=0).reduce(1)
        k = acc.cumulants()
        skew, kurt = acc.standardized()
        np.testing.assert_allclose(obs[f"{name}_mean"], k[1], rtol=1e-8, atol=1e-14)
        np.testing.assert_allclose(obs[f"{name}_variance"], k[2], rtol=1e-8)
        np.testing.assert_allclose(obs[f"{name}_skewness"], skew, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(obs[f"{name}_kurtosis"], kurt, rtol=1e-6, atol=1e-9)
        assert np.all(obs[f"{name}_variance_stderr"] > 0)
    exceed = (np.abs(freq) > THRESHOLD).mean(axis=(0, 2))
    np.testing.assert_allclose(obs["frequency_exceedance"], exceed, rtol=1e-12)
    ups = ((freq[:-1] <= THRESHOLD) & (freq[1:] > THRESHOLD)).sum(axis=(0, 2))
    per_hour = ups / ((len(freq) - 1) * R * DT) * 3600.0
    np.testing.assert_allclose(obs["frequency_upcrossings"], per_hour, rtol=1e-12)
    assert ups.sum() > 10 and 0 < exceed.min() and exceed.max() < 1, "the test needs crossings"
    loading = (np.abs(f0[None, :, None] + flow) > limit[None, :, None]).mean(axis=(0, 2))
    has = np.isfinite(limit)
    np.testing.assert_allclose(obs["loading_exceedance"][has], loading[has], rtol=1e-12)
    assert np.all(np.isnan(obs["loading_exceedance"][~has]))
    assert 0 < loading[has].max() < 1, "the test needs some, not all, samples over a limit"


def test_angles_alone_are_bitwise_unchanged_by_observables():
    system = _system()
    noise = LevyNoise(sigma=0.05, skewness=1.0, kurtosis=3.0, tau0=0.2)
    kw = dict(
        dt=DT,
        duration=DURATION,
        burn_in=BURN,
        realisations=R,
        seed=[1],
        dynamics="nonlinear",
        scheme="rk4",
    )
    plain = simulate(system, noise, [1, 3], **kw)
    more = simulate(system, noise, [1, 3], observables=["frequency", "flow"], **kw)
    assert plain.observables == {}
    for name in ("mean", "variance", "skewness", "kurtosis", "kurtosis_stderr"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(more, name))


def test_unknown_observable_is_refused():
    with pytest.raises(ValueError, match="observables must be among"):
        simulate(
            _system(),
            LevyNoise(sigma=0.05, skewness=0.0, kurtosis=0.0, tau0=0.2),
            [1],
            dt=DT,
            duration=2.0,
            realisations=1,
            seed=[0],
            observables=["voltage"],
        )


@pytest.mark.parametrize("scheme", ["rk4", "ros34pw2"])
def test_centre_of_inertia_reference_shifts_every_sample_by_the_weighted_mean(scheme):
    system = _system()
    noise = LevyNoise(sigma=0.05, skewness=1.0, kurtosis=3.0, tau0=0.2)
    weights = system.inertia / system.inertia.sum()
    everything = np.arange(system.n_nodes)
    kw = dict(
        dt=DT,
        duration=DURATION,
        burn_in=BURN,
        realisations=R,
        seed=[3],
        scheme=scheme,
        observe=everything,
        series_every=1,
    )
    plain = simulate(system, noise, [1, 3], **kw)
    centred = simulate(system, noise, [1, 3], angle_weights=weights, **kw)
    x = plain.series  # (S, N, R), relative to the plain mean
    expected = x - np.einsum("i,sir->sr", weights, x)[:, None, :]
    np.testing.assert_allclose(centred.series, expected, rtol=0, atol=1e-13)
    acc = MomentAccumulator.from_block(expected, axis=0).reduce(1)
    np.testing.assert_allclose(centred.variance, acc.cumulants()[2], rtol=1e-8)
    assert not np.allclose(centred.variance, plain.variance, rtol=1e-3)


def test_angle_weights_must_sum_to_one():
    with pytest.raises(ValueError, match="angle_weights must sum to 1"):
        simulate(
            _system(),
            LevyNoise(sigma=0.05, skewness=0.0, kurtosis=0.0, tau0=0.2),
            [1],
            dt=DT,
            duration=2.0,
            realisations=1,
            seed=[0],
            angle_weights=np.ones(6),
        )
