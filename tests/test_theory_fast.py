"""The fast paths of the exact theory: interpolated sampling and the eigensolver driver.

The oscillatory quadrature samples the response at Chebyshev points of blocks of panels
and interpolates it to the panels' nodes; the modes come from LAPACK's divide and conquer
eigensolver. Neither may cost accuracy: the interpolation error is bounded by the
Chebyshev coefficients' tail, the eigenvectors are orthonormal to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest
from theory_helpers import levy_rates

import gridnoise.theory as th
from gridnoise.theory import _exact, _quadrature


@pytest.mark.parametrize("n", [8, 32, 64])
def test_interpolation_reach_bounds_the_error_of_every_exponential(n):
    """exp(z t) with |z| (b - a)/2 <= reach is carried to within eps of its maximum."""
    eps = 1e-10
    reach = _quadrature.interpolation_reach(n, eps)
    assert reach > 0.0
    a, b = 2.0, 2.0 + 2.0 * reach  # |z| = 1: half-width times |z| is the reach
    points = _quadrature.chebyshev_points(n, a, b)
    targets = np.linspace(a, b, 501)
    m = _quadrature.interpolation_matrix(n, a, b, targets)
    for angle in np.linspace(0.0, np.pi / 2, 7):  # from pure oscillation to pure decay
        z = np.exp(1j * (np.pi / 2 + angle))
        exact = np.exp(z * targets)
        err = np.abs(m @ np.exp(z * points) - exact).max() / np.abs(exact).max()
        assert err <= eps
    # and the bound is not loose: 1.3 times the reach already fails for the oscillation
    wide = _quadrature.interpolation_matrix(n, a, a + 2.6 * reach, targets * 1.3 - 0.6)
    z = 1j
    pts = _quadrature.chebyshev_points(n, a, a + 2.6 * reach)
    assert np.abs(wide @ np.exp(z * pts) - np.exp(z * (targets * 1.3 - 0.6))).max() > eps


def test_interpolated_sampling_agrees_with_evaluation_at_every_node(operating_point, monkeypatch):
    """case118, homogeneous inertia: sampled-and-interpolated = evaluated at all nodes.

    Both use the same panels and Gauss-Legendre nodes; the sampled rule evaluates the
    response at a third of the times, and the results agree to far below ``tol``.
    """
    L = operating_point("case118").laplacian
    modes = th.laplacian_modes(L)
    tau0, tol = 0.2, 1e-8
    fast = th.stationary_cumulants(
        L, 1.0, 0.5, [0, 7, 40], tau0, levy_rates(tau0), modes=modes, tol=tol
    )
    samples = []
    original = _exact._integrate_powers

    def spy(family, orders, tol, **kw):
        amp, _ = _exact._amplitudes(family, kw.get("direct"))
        nodes, *_rest, blocks = _exact._rule(family, amp, orders, tol, kw.get("start", 1 / 3))
        samples.append(
            (nodes.size, sum(b.hi - b.lo if b.times is None else b.times.size for b in blocks))
        )
        return original(family, orders, tol, **kw)

    monkeypatch.setattr(_exact, "_integrate_powers", spy)
    th.stationary_cumulants(L, 1.0, 0.5, [0, 7, 40], tau0, levy_rates(tau0), modes=modes, tol=tol)
    ((n_nodes, n_samples),) = samples
    assert n_samples < 0.5 * n_nodes
    monkeypatch.setattr(_exact, "_INTERPOLATION_FLOOR", 1.0)  # every node evaluated
    slow = th.stationary_cumulants(
        L, 1.0, 0.5, [0, 7, 40], tau0, levy_rates(tau0), modes=modes, tol=tol
    )
    for p in (2, 3, 4):
        scale = np.abs(slow[p]).max()
        assert np.all(
            np.abs(fast[p] - slow[p]) <= 1e-2 * tol * np.maximum(np.abs(slow[p]), 1e-3 * scale)
        )


def test_modes_are_orthonormal_to_rounding_on_the_merged_gb_grid(shipped_grid):
    """The modal sums assume U^T U = I and L U = U Lambda; the driver keeps both ~1e-14.

    (LAPACK's MRRR driver ``syevr`` left |U^T U - I| ~ 2e-12 on this grid, above the
    1e-13 relative accuracy the theory's tests ask of the quadrature.)
    """
    from gridnoise.operating_point import solve_operating_point

    L = solve_operating_point(shipped_grid("gb", merge_below=1e-4)).laplacian
    modes = th.laplacian_modes(L)
    U, lam = modes.eigenvectors, modes.eigenvalues
    n = L.shape[0]
    assert np.abs(U.T @ U - np.eye(n - 1)).max() < 1e-13
    residual = np.abs(L @ U - U * lam).max() / lam.max()
    assert residual < 1e-14


@pytest.mark.parametrize("tau0", [0.2, 5.0])
def test_each_source_on_its_own_rule_gives_the_shared_rules_cumulants(
    operating_point, monkeypatch, tau0
):
    """Independent sources add their cumulants; integrating each on its own rule is exact.

    case118, homogeneous inertia, four sources (one repeated: two independent sources at
    one bus). Forced onto the per-source path (which large grids take), angles and
    frequencies agree with the rule shared by all sources to within ``tol`` of every
    node's scale, and each source's rule samples no more times than the shared one.
    """
    L = operating_point("case118").laplacian
    modes = th.laplacian_modes(L)
    tol, sources = 1e-8, [0, 7, 40, 7]
    rates = levy_rates(tau0)
    kw = dict(modes=modes, tol=tol)
    shared = th.stationary_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    shared_f = th.frequency_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    samples = []
    original = _exact._integrate_group

    def spy(family, orders, tol, **kwargs):
        amp, _ = _exact._amplitudes(family, kwargs.get("direct"))
        *_rest, blocks = _exact._rule(family, amp, orders, tol, kwargs.get("start", 1 / 3))
        samples.append(
            (
                family.X.shape[1],
                sum(b.hi - b.lo if b.times is None else b.times.size for b in blocks),
            )
        )
        return original(family, orders, tol, **kwargs)

    monkeypatch.setattr(_exact, "_integrate_group", spy)
    th.stationary_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    ((n_shared, t_shared),) = samples
    assert n_shared == len(sources)
    monkeypatch.setattr(_exact, "_PER_SOURCE_NODES", 0)
    samples.clear()
    alone = th.stationary_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    assert [s for s, _ in samples] == [1] * len(sources)
    assert max(t for _, t in samples) <= t_shared
    alone_f = th.frequency_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    for got, ref in ((alone, shared), (alone_f, shared_f)):
        for p in (2, 3, 4):
            scale = np.abs(ref[p]).max()
            assert np.all(
                np.abs(got[p] - ref[p]) <= tol * np.maximum(np.abs(ref[p]), 1e-3 * scale)
            ), p


@pytest.mark.parametrize("tau0", [0.2, 100.0])
def test_octave_bands_of_slower_modes_sampled_at_fewer_points_change_nothing(
    operating_point, monkeypatch, tau0
):
    """case118, homogeneous inertia: the banded sampling equals one band to far below tol.

    Modes slower than a block's fastest are evaluated at the fewer Chebyshev points their
    own poles need (the same interpolation bound) and resampled to the block's points,
    which carries their polynomial exactly; angles and frequencies agree with the
    unbanded quadrature to 1e-2 tol of every node's scale, and the GEMMs do fewer flops.
    Every band that can is resampled (on 117 modes the flop rule alone rarely pays).
    """
    L = operating_point("case118").laplacian
    modes = th.laplacian_modes(L)
    tol, sources = 1e-8, [0, 7, 40]
    rates = levy_rates(tau0)
    kw = dict(modes=modes, tol=tol)
    flops = []
    original = _exact._combine

    def spy(phi, X, out, k):
        flops.append(phi.shape[0] * X.shape[1] * k)
        return original(phi, X, out, k)

    monkeypatch.setattr(_exact, "_combine", spy)
    monkeypatch.setattr(_exact, "_RESAMPLE_COST", 0.0)
    banded = th.stationary_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    banded_f = th.frequency_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    banded_flops = sum(flops)
    flops.clear()
    monkeypatch.setattr(_exact, "_BANDS", 1)
    one = th.stationary_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    one_f = th.frequency_cumulants(L, 1.0, 0.5, sources, tau0, rates, **kw)
    assert banded_flops < 0.9 * sum(flops)
    for got, ref in ((banded, one), (banded_f, one_f)):
        for p in (2, 3, 4):
            scale = np.abs(ref[p]).max()
            assert np.all(
                np.abs(got[p] - ref[p]) <= 1e-2 * tol * np.maximum(np.abs(ref[p]), 1e-3 * scale)
            ), p


def test_compiled_cosines_power_sums_and_amplitudes_match_numpy():
    """The compiled loops of the quadrature compute what their numpy forms do, to rounding.

    ``cos(omega t + phase)`` up to |x| = 1e5 rad (14 000 turns) within 1e-14 (the
    argument's own rounding there is 1.5e-11); the weighted power sums and the modes'
    node-relative amplitude bounds (real and complex output weights) to 1e-13 relative.
    """
    from gridnoise.theory import _kernels

    rng = np.random.default_rng(5)
    t = np.sort(rng.uniform(0.0, 400.0, 37))
    omega, phase = rng.uniform(0.0, 250.0, 301), rng.uniform(-np.pi, np.pi, 301)
    amplitude = rng.uniform(0.5, 2.0, 301)
    out = np.empty((t.size, omega.size))
    _kernels.cosines(t, omega, phase, amplitude, out)
    assert np.abs(out - amplitude * np.cos(np.outer(t, omega) + phase)).max() <= 1e-14
    h, w = rng.standard_normal((23, 70)), rng.uniform(size=(2, 23))
    sums = np.zeros((3, 2, 70))
    _kernels.power_sums(h, w, sums)
    for p in (2, 3, 4):
        np.testing.assert_allclose(sums[p - 2], w @ h**p, rtol=1e-13, atol=1e-13)
    for Y in (rng.standard_normal((40, 30)), rng.standard_normal((40, 30)) * (1 + 1j)):
        weight, g0 = rng.uniform(size=30), rng.uniform(size=40) * 0.1
        g0[3] = 0.0
        scale = np.maximum(g0, (np.abs(Y) * weight).max(axis=1))
        amp = weight * (np.abs(Y) / scale[:, None]).max(axis=0)
        np.testing.assert_allclose(_kernels.mode_amplitudes(Y, weight, g0.copy()), amp, rtol=1e-13)
