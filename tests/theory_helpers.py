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
