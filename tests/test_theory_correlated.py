"""Correlated sources in the exact theory: delta P_s = sqrt(rho) C + sqrt(1 - rho) I_s.

References independent of the theory engine: an augmented state space with one OU state
per component (C and every I_s) whose impulse responses are integrated by brute force
(``scipy.linalg.expm`` at composite Gauss-Legendre nodes), a Lyapunov solve for kappa_2,
and the pseudo-inverse of L for tau0 = inf.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from theory_helpers import A3, A4, SIGMA, levy_rates, random_laplacian, swing_state_space

import gridnoise.theory as th

RHO = 0.3
SOURCES = [1, 3, 3, 4]  # node 3 carries two sources


def component_rates(tau0: float, rho: float) -> dict[int, float]:
    """c_p of C and of every I_s: the marginal's c_p / (rho^{p/2} + (1 - rho)^{p/2})."""
    c = levy_rates(tau0)
    return {p: c[p] / (1.0 if p == 2 else rho ** (p / 2) + (1 - rho) ** (p / 2)) for p in c}


def mixed_profile(n: int, rng):
    """Generators (even nodes) with inertia and droop-raised damping; loads first order."""
    gen = np.arange(n) % 2 == 0
    m = np.where(gen, rng.uniform(0.2, 1.0, n), 0.0)
    d = np.where(gen, 1.0 + 1.0 / 0.05 * rng.uniform(0.02, 0.06, n), rng.uniform(0.3, 0.8, n))
    return m, d


def correlated_system(L, m, d, sources, tau0, rho):
    """``(A, inputs, n)``: states (theta, omega of inertial nodes, C, I_1..I_S).

    ``delta P_j = sum_s [j = s] (sqrt(rho) C + sqrt(1 - rho) I_s)``; ``inputs`` are the
    state indices of the S + 1 independent OU components.
    """
    E = np.zeros((L.shape[0], 1 + len(sources)))  # feed-in per unit of each component
    for k, s in enumerate(sources):
        E[s, 0] += np.sqrt(rho)
        E[s, 1 + k] += np.sqrt(1 - rho)
    A, comp = swing_state_space(L, m, d, E, tau0)
    return A, comp, L.shape[0]


def brute_force(L, m, d, sources, tau0, rho, outputs, t_end=40.0, panels=120):
    """``{p: sum_j c~_p int (outputs @ expm(A t) e_j)^p dt}`` over the components j."""
    A, comp, _ = correlated_system(L, m, d, sources, tau0, rho)
    x, w = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(0.0, t_end, panels + 1)
    half = 0.5 * np.diff(edges)
    t = ((edges[:-1] + half)[:, None] + half[:, None] * x).ravel()
    wt = (half[:, None] * w).ravel()
    c = component_rates(tau0, rho)
    out = {p: 0.0 for p in c}
    for tk, wk in zip(t, wt, strict=True):
        h = outputs(A) @ scipy.linalg.expm(A * tk)[:, comp]  # (outputs, components)
        for p in c:
            out[p] = out[p] + c[p] * wk * (h**p).sum(axis=1)
    return out


def angles(n):
    return lambda A: np.hstack([np.eye(n) - 1.0 / n, np.zeros((n, A.shape[0] - n))])


def frequencies(n):
    return lambda A: A[:n] / (2.0 * np.pi)  # theta' of every node, absolute


@pytest.mark.parametrize("observable", ["angle", "frequency", "flow"])
def test_correlated_cumulants_equal_brute_force_state_space(observable):
    """Mixed inertia, droop-raised generator damping, rho > 0, a repeated bus: <= 1e-6."""
    rng = np.random.default_rng(21)
    n, tau0 = 6, 0.8
    L = random_laplacian(21, n)
    m, d = mixed_profile(n, rng)
    rates = levy_rates(tau0)
    lines = np.array([[0, 1], [2, 3], [4, 5], [1, 4]])
    if observable == "angle":
        got = th.stationary_cumulants(L, m, d, SOURCES, tau0, rates, tol=1e-10, correlation=RHO)
        out = angles(n)
    elif observable == "frequency":
        got = th.frequency_cumulants(L, m, d, SOURCES, tau0, rates, tol=1e-10, correlation=RHO)
        out = frequencies(n)
    else:
        got = th.flow_cumulants(L, m, d, SOURCES, tau0, lines, rates, tol=1e-10, correlation=RHO)
        coef = -L[lines[:, 0], lines[:, 1]]

        def out(A):
            rows = np.zeros((len(lines), A.shape[0]))
            rows[np.arange(len(lines)), lines[:, 0]] = coef
            rows[np.arange(len(lines)), lines[:, 1]] = -coef
            return rows

    ref = brute_force(L, m, d, SOURCES, tau0, RHO, out)
    for p in (2, 3, 4):
        np.testing.assert_allclose(got[p], ref[p], rtol=1e-6, atol=1e-9 * np.abs(ref[p]).max())


@pytest.mark.parametrize("profile", ["first order", "uniform m/d", "mixed"])
def test_correlated_variance_equals_lyapunov_solution(profile):
    """kappa_2 = diag(C S C^T), A S + S A^T + B diag(c~_2) B^T = 0, on every route."""
    rng = np.random.default_rng(22)
    n, tau0 = 6, 2.0
    L = random_laplacian(22, n)
    m, d = {
        "first order": (np.zeros(n), rng.uniform(0.3, 2.0, n)),
        "uniform m/d": (0.4 * (dd := rng.uniform(0.3, 2.0, n)), dd),
        "mixed": mixed_profile(n, rng),
    }[profile]
    rates = levy_rates(tau0)
    got = th.stationary_cumulants(L, m, d, SOURCES, tau0, rates, (2,), tol=1e-12, correlation=0.6)
    A, comp, _ = correlated_system(L, m, d, SOURCES, tau0, 0.6)
    # relative angles: project the uniform rotation out of the state (a zero mode of A)
    size = A.shape[0]
    v0 = np.zeros(size)
    v0[:n] = 1.0
    w0 = scipy.linalg.null_space(A.T)[:, 0]
    shifted = A - np.outer(v0, w0 / (w0 @ v0))
    B = np.zeros((size, comp.size))
    B[comp, np.arange(comp.size)] = 1.0
    S = scipy.linalg.solve_continuous_lyapunov(shifted, -rates[2] * B @ B.T)
    C = np.hstack([np.eye(n) - 1.0 / n, np.zeros((n, size - n))])
    np.testing.assert_allclose(got[2], np.diag(C @ S @ C.T), rtol=1e-9)


def test_quasi_static_correlated_cumulants_are_green_function_sums():
    """tau0 = inf: kappa_p = k~_p [(1-rho)^{p/2} sum_s G_s^p + rho^{p/2} (sum_s G_s)^p]."""
    rng = np.random.default_rng(23)
    n = 7
    L = random_laplacian(23, n)
    m, d = mixed_profile(n, rng)
    kap = {2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    got = th.stationary_cumulants(L, m, d, SOURCES, np.inf, source_cumulants=kap, correlation=RHO)
    Lp = np.linalg.pinv(L)
    G = np.array([Lp @ (np.eye(n)[s] - d / d.sum()) for s in SOURCES])
    G -= G.mean(axis=1, keepdims=True)
    for p in (2, 3, 4):
        scale = 1.0 if p == 2 else RHO ** (p / 2) + (1 - RHO) ** (p / 2)
        ref = (
            kap[p] / scale * ((1 - RHO) ** (p / 2) * (G**p).sum(0) + RHO ** (p / 2) * G.sum(0) ** p)
        )
        np.testing.assert_allclose(got[p], ref, rtol=1e-10)


def test_zero_correlation_is_bit_identical_to_independent_sources():
    rng = np.random.default_rng(24)
    L = random_laplacian(24, 6)
    m, d = mixed_profile(6, rng)
    rates = levy_rates(0.5)
    plain = th.stationary_cumulants(L, m, d, SOURCES, 0.5, rates)
    zero = th.stationary_cumulants(L, m, d, SOURCES, 0.5, rates, correlation=0.0)
    for p in plain:
        assert np.array_equal(plain[p], zero[p])


def test_injection_patterns_equal_node_indices():
    """A pattern matrix of unit columns gives what the node indices give (1e-12)."""
    rng = np.random.default_rng(25)
    n = 6
    L = random_laplacian(25, n)
    m, d = mixed_profile(n, rng)
    rates = levy_rates(0.9)
    patterns = np.eye(n)[:, SOURCES]
    for fn in (th.stationary_cumulants, th.frequency_cumulants):
        a = fn(L, m, d, SOURCES, 0.9, rates)
        b = fn(L, m, d, patterns, 0.9, rates)
        for p in a:
            np.testing.assert_allclose(b[p], a[p], rtol=1e-12, atol=1e-15 * np.abs(a[p]).max())
    np.testing.assert_allclose(
        th.damped_green_function(L, d, patterns), th.damped_green_function(L, d, SOURCES)
    )


def test_many_correlated_sources_saturate_at_the_common_factor_limit():
    """M = 1,000 sources (repeated buses): standardized cumulants -> the common factor's,
    within the predicted O(1/M) gap; at long tau0 the limit is a~_p sign(G~)^p."""
    rng = np.random.default_rng(26)
    n, rho = 8, 0.3
    L = random_laplacian(26, n)
    m, d = mixed_profile(n, rng)
    buses = np.array([0, 2, 5])
    share = np.array([5, 3, 2])  # the proportions in which the buses carry the sources
    a_tilde = {3: A3 / (rho**1.5 + (1 - rho) ** 1.5), 4: A4 / (rho**2 + (1 - rho) ** 2)}
    for tau0 in (0.5, 1e4):
        rates = levy_rates(tau0)
        limit = dict(
            zip((3, 4), th.common_factor_limit(
                L, m, d, np.repeat(buses, share), tau0, rates, correlation=rho
            ), strict=True)
        )  # fmt: skip
        gaps = {}
        for big in (100, 1000):
            src = np.repeat(buses, share * (big // 10))
            got = dict(zip((2, 3, 4), th.standardize(
                th.stationary_cumulants(L, m, d, src, tau0, rates, correlation=rho)
            ), strict=True))  # fmt: skip
            # r_i: the independent parts' share of kappa_2 relative to the common factor's
            indep = th.stationary_cumulants(L, m, d, src, tau0, rates, (2,))[2] * (1 - rho)
            r = indep / (got[2] - indep)
            for p in (3, 4):
                gap = np.abs(got[p] - limit[p])
                # first order in r: lambda_p(M) = lambda_p(inf) (1 - p r / 2) + O(r)
                assert np.all(gap <= 2.0 * p * r * np.maximum(abs(a_tilde[p]), np.abs(limit[p])))
            gaps[big, "r"] = r
        # the bound's scale r falls like 1/M, so the gap does
        np.testing.assert_allclose(gaps[1000, "r"], gaps[100, "r"] / 10, rtol=1e-6)
    # tau0 = inf: the common factor's response is G~ C, so lambda_p = a~_p sign(G~)^p
    np.testing.assert_allclose(limit[4], a_tilde[4], rtol=1e-2)  # tau0 = 1e4 s: close
    g = th.damped_green_function(L, d, np.repeat(buses, share)).sum(axis=0)
    kap = {2: SIGMA**2, 3: A3 * SIGMA**3, 4: A4 * SIGMA**4}
    skew, kurt = th.common_factor_limit(
        L, m, d, np.repeat(buses, share), np.inf, source_cumulants=kap, correlation=rho
    )
    np.testing.assert_allclose(skew, a_tilde[3] * np.sign(g), rtol=1e-10)
    np.testing.assert_allclose(kurt, np.full(n, a_tilde[4]), rtol=1e-10)


def test_correlation_needs_one_law_and_a_valid_rho():
    L = random_laplacian(27, 5)
    rates = levy_rates(1.0)
    with pytest.raises(ValueError, match="one law for every source"):
        th.stationary_cumulants(
            L, 0.0, 1.0, [0, 1], 1.0, {**rates, 3: [rates[3], 0.0]}, correlation=0.2
        )
    for bad in (-0.1, 1.0, np.nan):
        with pytest.raises(ValueError, match=r"correlation must lie in \[0, 1\)"):
            th.stationary_cumulants(L, 0.0, 1.0, [0, 1], 1.0, rates, correlation=bad)


def stepped_brute_force(L, m, d, sources, tau0, rho, outputs, t_end, panels):
    """:func:`brute_force` on equal panels with ``expm(A t)`` at the Gauss-Legendre nodes
    of panel k as ``expm(A x_j) expm(A h)^k`` (16 + 1 exponentials instead of one per
    node): the same quadrature, cheap enough for the many panels fast modes need."""
    A, comp, _ = correlated_system(L, m, d, sources, tau0, rho)
    x, w = np.polynomial.legendre.leggauss(16)
    h = t_end / panels
    nodes = [scipy.linalg.expm(A * (0.5 * h * (1 + xj)))[:, comp] for xj in x]
    step = scipy.linalg.expm(A * h)
    c = component_rates(tau0, rho)
    out = {p: 0.0 for p in c}
    rows = outputs(A)
    for _k in range(panels):
        for node, wj in zip(nodes, w, strict=True):
            resp = rows @ node
            for p in c:
                out[p] = out[p] + c[p] * 0.5 * h * wj * (resp**p).sum(axis=1)
        rows = rows @ step
    return out


def droop_grid():
    """A 6-bus stand-in with the grid loaders' fields: three synchronous machines (300, 800
    and 500 MVA) and three loads (400, 900, 600 MW), 100 MVA base, 50 Hz."""
    from types import SimpleNamespace

    return SimpleNamespace(
        n_buses=6,
        bus_numbers=np.arange(1, 7),
        is_generator=np.array([True, False, True, False, True, False]),
        gen_rating_mva=np.array([300.0, 0.0, 800.0, 0.0, 500.0, 0.0]),
        is_inverter=np.zeros(6, dtype=bool),
        base_mva=100.0,
        frequency_hz=50.0,
        load_mw=np.array([0.0, 400.0, 0.0, 900.0, 0.0, 600.0]),
    )


@pytest.mark.parametrize(
    "profile",
    [
        {"name": "realistic"},  # 5 % droop: d = gamma m + S_n/(R omega_0 S_base)
        {"name": "low_inertia", "fraction": 0.34, "seed": 1, "m_v": 4.0, "d_v": 20.0},
    ],
    ids=["realistic-droop", "low_inertia-grid-forming"],
)
def test_correlated_cumulants_with_the_droop_profiles_equal_brute_force(profile):
    """The shipped profiles' m, d (primary control on the machines; a grid-forming
    converter's virtual inertia m_v and damping d_v), rho = 0.3: angle cumulants of the
    engine equal the state space's, <= 1e-6 relative."""
    from gridnoise.inertia import inertia_profile

    params = dict(profile)
    m, d = inertia_profile(droop_grid(), params.pop("name"), **params)
    m0, d0 = inertia_profile(droop_grid(), "realistic", droop=0)
    gen = np.array([0, 2, 4])
    assert np.all(d[gen] > d0[gen] + 0.1)  # the droop term dominates the machines' damping
    # weak lines (0.1 x a random graph): the fastest first-order mode d/lambda ~ 0.03 s
    L = 0.1 * random_laplacian(31, 6)
    tau0 = 0.8
    rates = levy_rates(tau0)
    got = th.stationary_cumulants(L, m, d, SOURCES, tau0, rates, tol=1e-10, correlation=RHO)
    ref = stepped_brute_force(L, m, d, SOURCES, tau0, RHO, angles(6), t_end=60.0, panels=1500)
    for p in (2, 3, 4):
        np.testing.assert_allclose(got[p], ref[p], rtol=1e-6, atol=1e-9 * np.abs(ref[p]).max())
