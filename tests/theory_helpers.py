"""Shared fixtures of the theory tests: small random graphs and Lévy-OU rates."""

from __future__ import annotations

import numpy as np

SIGMA, A3, A4 = 0.7, -0.8, 2.0


def random_laplacian(seed: int, n: int, density: float = 0.6, spread: float = 0.5) -> np.ndarray:
    """Connected weighted graph: a random spanning path plus random extra edges.

    Edge weights are log-uniform over ``10^-spread .. 10^spread`` (``spread`` sets the
    stiffness ``lambda_N / lambda_2``).
    """
    rng = np.random.default_rng(seed)
    W = np.zeros((n, n))
    order = rng.permutation(n)
    for a, b in zip(order[:-1], order[1:], strict=True):
        W[a, b] = W[b, a] = 1.0
    W = np.maximum(W, np.triu(rng.uniform(size=(n, n)) < density, 1))
    W = np.triu(W, 1) * 10.0 ** rng.uniform(-spread, spread, size=(n, n))
    W = W + W.T
    return np.diag(W.sum(axis=1)) - W


def levy_rates(tau0: float) -> dict[int, float]:
    """c_p of a Lévy-driven OU with stationary sigma, a3, a4: c_p = p kappa_p / tau0."""
    return {2: 2 * SIGMA**2 / tau0, 3: 3 * A3 * SIGMA**3 / tau0, 4: 4 * A4 * SIGMA**4 / tau0}


def swing_state_space(L, m, d, E, tau0):
    """``(A, inputs)``: the linear swing equations driven by independent OU components.

    States: theta (all nodes), omega of the inertial nodes (m > 0), then one OU state per
    column of ``E`` (``E[j, k]``: feed-in at node j per unit of component k); loads
    (m = 0) are first order, ``d theta = (-L theta + E c) / d``. ``inputs`` are the state
    indices of the components.
    """
    n = L.shape[0]
    inertial, first = np.flatnonzero(m > 0), np.flatnonzero(m == 0)
    n_i, n_c = inertial.size, E.shape[1]
    A = np.zeros((n + n_i + n_c, n + n_i + n_c))
    om, comp = n + np.arange(n_i), n + n_i + np.arange(n_c)
    A[np.ix_(first, range(n))] = -L[first] / d[first, None]
    A[np.ix_(first, comp)] = E[first] / d[first, None]
    A[inertial, om] = 1.0
    A[np.ix_(om, range(n))] = -L[inertial] / m[inertial, None]
    A[om, om] = -d[inertial] / m[inertial]
    A[np.ix_(om, comp)] = E[inertial] / m[inertial, None]
    A[comp, comp] = -1.0 / tau0
    return A, comp


def augmented(L, m, d, sources, tau0):
    """``(A, B)``: states (theta, omega of inertial nodes, delta P of each source)."""
    E = np.zeros((L.shape[0], len(sources)))
    E[sources, np.arange(len(sources))] = 1.0
    A, comp = swing_state_space(L, m, d, E, tau0)
    B = np.zeros((A.shape[0], len(sources)))
    B[comp, np.arange(len(sources))] = 1.0
    return A, B
