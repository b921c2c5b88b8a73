"""Per-job outputs that the analyses build on, checked against the exact theory."""

import textwrap

import numpy as np
import pytest

from gridnoise.job import run_job
from gridnoise.jobs import prepare_sweep

CONFIG = textwrap.dedent("""\
    name: participation
    seed: 5
    grid: {case: case118}
    inertia:
      - {profile: homogeneous, m: 1.0, d: 0.5}
      - {profile: realistic, droop: 0}
    noise: {model: levy, sigma: 0.05, skewness: -0.5, kurtosis: 2.0, tau0: [1.0e5, 1.0e6]}
    sources: {n_sources: [1, 5, 20], placements: 1, nested: true}
    simulation: false
    """)


@pytest.fixture(scope="module")
def jobs(tmp_path_factory):
    path = tmp_path_factory.mktemp("job") / "participation.yaml"
    path.write_text(CONFIG)
    _cfg, _text, _ctx, space, _template, _fn = prepare_sweep(path)
    return [
        (space.job(k).params, run_job(space.job(k).params, space.job(k).seed, config_text=CONFIG))
        for k in range(space.size)
    ]


def test_participation_number_is_a4_over_the_long_tau0_kurtosis(jobs):
    # eq_moments summed over M identical independent sources: in the long-τ0 limit the
    # excess kurtosis is a4 Σ_s G̃1⁴ / (Σ_s G̃1²)² = a4 / P_i, with G̃1 the damping-weighted
    # response (uniform damping: G1). At finite τ0 the exact kurtosis differs by O(1/τ0):
    # going from τ0 = 1e5 s to 1e6 s must shrink a4/(kurtosis P) − 1 tenfold at every
    # node where that expansion holds (|error| < 1%; near a sign change of G1 it does not
    # yet, and the kurtosis there is larger: paper Sec. IV). ``realistic`` without primary
    # control: with the default 5 % droop the relaxation is ~7x faster, and at τ0 = 1e6 s
    # the O(1/τ0) error (~1e-7) meets the theory's own relative accuracy (THEORY_TOL 1e-6),
    # a τ0-independent offset of 1e-7 measured at a few nodes, which the ratio test reads.
    by_key = {}
    for params, out in jobs:
        p = out.participation_number.values
        assert out.participation_number.dims == ("node",)
        assert np.all((p >= 1 - 1e-12) & (p <= params["n_sources"] + 1e-9))
        key = (params["inertia"], params["n_sources"])
        by_key.setdefault(key, {})[params["tau0"]] = (p, 2.0 / out.theory_kurtosis.values)
    assert len(by_key) == 6
    for key, runs in by_key.items():
        (p, short), (p_again, long) = runs[1e5], runs[1e6]
        np.testing.assert_array_equal(p, p_again)  # P does not depend on τ0
        e_short, e_long = short / p - 1, long / p - 1
        assert np.median(np.abs(e_short)) < 1e-3, key
        regular = np.abs(e_long) < 1e-2
        assert regular.mean() > 0.9, key
        ratio = e_short[regular] / e_long[regular]
        assert np.all((ratio > 9.0) & (ratio < 11.0)), (key, ratio.min(), ratio.max())


def test_one_source_has_participation_one(jobs):
    for params, out in jobs:
        if params["n_sources"] == 1:
            np.testing.assert_allclose(out.participation_number.values, 1.0, rtol=1e-12)
