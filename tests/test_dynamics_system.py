"""SwingSystem validation, its derived Laplacian, and the compiled sine and line forces."""

from __future__ import annotations

import numpy as np
import pytest

from gridnoise.dynamics import SwingSystem
from gridnoise.dynamics._kernels import fast_sin, line_forces


def ring_system(n=6, b=2.0, m=1.0, d=0.5, seed=0, spread=0.3) -> SwingSystem:
    """A ring with angles θ⁰ drawn in ±spread and injections that balance them exactly."""
    rng = np.random.default_rng(seed)
    edges = np.array([[i, (i + 1) % n] for i in range(n)])
    theta0 = rng.uniform(-spread, spread, n)
    bs = np.full(n, b)
    i, j = edges.T
    flow = bs * np.sin(theta0[i] - theta0[j])
    power = np.bincount(i, flow, n) - np.bincount(j, flow, n)
    return SwingSystem(edges, bs, power, np.full(n, m), np.full(n, d), theta0)


def test_operating_point_balances_and_laplacian_matches_definition():
    # the injections are built from θ⁰, so eq:powerflow holds to rounding; L is the
    # cos-weighted Laplacian of the definition under eq:swinglin
    s = ring_system()
    assert np.max(np.abs(s.mismatch)) < 1e-14
    lap = s.laplacian.toarray()
    n = s.n_nodes
    ref = np.zeros((n, n))
    for (i, j), b in zip(s.edges, s.susceptance, strict=True):
        w = b * np.cos(s.theta0[i] - s.theta0[j])
        ref[i, j] -= w
        ref[j, i] -= w
        ref[i, i] += w
        ref[j, j] += w
    np.testing.assert_allclose(lap, ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(lap.sum(axis=1), 0.0, atol=1e-14)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"inertia": [1.0, -1.0, 1.0]}, "inertia must be >= 0"),
        ({"damping": [1.0, 0.0, 1.0]}, "damping must be > 0"),
        ({"power": [0.0, np.nan, 0.0]}, "power must be finite"),
        ({"theta0": [0.0, 0.0]}, "theta0 has shape"),
        ({"edges": [[0, 1], [1, 3], [2, 0]]}, "outside 0..2"),
        ({"edges": [[0, 1], [1, 1], [2, 0]]}, "self-loop"),
        ({"theta0": [0.0, 1.0, 2.7]}, "π/2"),
        ({"susceptance": [1.0, 1.0]}, "susceptance has shape"),
    ],
)
def test_invalid_systems_are_refused(change, message):
    args = {
        "edges": [[0, 1], [1, 2], [2, 0]],
        "susceptance": [1.0, 1.0, 1.0],
        "power": [0.0, 0.0, 0.0],
        "inertia": [1.0, 1.0, 0.0],
        "damping": [0.5, 0.5, 0.5],
        "theta0": [0.0, 0.0, 0.0],
    }
    args.update(change)
    with pytest.raises(ValueError, match=message):
        SwingSystem(**args)


def test_fast_sine_is_accurate_to_a_few_ulp_on_its_range():
    # |x| ≤ 3π/2 covers every stage value of a synchronous run (|x| ≤ π/2 at step ends)
    x = np.linspace(-1.5 * np.pi, 1.5 * np.pi, 200_001)
    got = np.array([fast_sin(v) for v in x[::50]])
    np.testing.assert_allclose(got, np.sin(x[::50]), rtol=0, atol=4e-16)
    small = np.geomspace(1e-300, 1e-3, 50)
    np.testing.assert_allclose([fast_sin(v) for v in small], np.sin(small), rtol=2e-16)
    assert fast_sin(-0.7) == -fast_sin(0.7)  # odd exactly: flows antisymmetric


def test_line_forces_match_numpy_and_flag_lines_past_half_pi():
    s = ring_system(n=5)
    rng = np.random.default_rng(3)
    r = 7
    state = rng.normal(scale=0.05, size=(5, r))
    force = np.zeros((5, r))
    heads, tails = (np.ascontiguousarray(c) for c in s.edges.T)
    cols = (np.uint64(0), np.uint64(r))

    def forces(linear):
        return line_forces(
            state, *cols, heads, tails, s.susceptance, s.edge_delta0, linear, force, True, True
        )

    assert forces(False) == 0
    theta = s.theta0[:, None] + state
    flow = s.susceptance[:, None] * np.sin(theta[heads] - theta[tails])
    ref = np.zeros((5, r))
    np.add.at(ref, heads, flow)
    np.add.at(ref, tails, -flow)
    np.testing.assert_allclose(force, ref, rtol=0, atol=1e-15)
    state[2, 4] = 3.0  # two lines of node 2 pass π/2 in realisation 4
    assert forces(False) == 2
    state[2, 4] = np.nan
    assert forces(True) == 2


def random_system(
    n=8, seed=0, first_order=0.5, b=(1.0, 5.0), spread=0.2, m=(0.5, 2.0), d=(0.3, 1.0)
) -> SwingSystem:
    """A random connected graph (tree plus chords), random m (a share zero) and d."""
    rng = np.random.default_rng(seed)
    pairs = {(int(rng.integers(0, i)), i) for i in range(1, n)}
    for a, c in rng.integers(0, n, size=(n // 2, 2)):
        if a != c:
            pairs.add((int(min(a, c)), int(max(a, c))))
    edges = np.array(sorted(pairs))
    bs = rng.uniform(*b, len(edges))
    theta0 = rng.uniform(-spread, spread, n)
    i, j = edges.T
    flow = bs * np.sin(theta0[i] - theta0[j])
    power = np.bincount(i, flow, n) - np.bincount(j, flow, n)
    inertia = rng.uniform(*m, n) * (rng.random(n) >= first_order)
    return SwingSystem(edges, bs, power, inertia, rng.uniform(*d, n), theta0)
