"""Base class of the feed-in noise processes and the closed forms they share.

A noise process is an Ornstein–Uhlenbeck-type process δP(t) with correlation time
τ0 and stationary autocovariance σ² e^{−|t−t'|/τ0} (reference paper, `eq:2pcorr`).
The integrator advances it in blocks of steps of fixed length dt and holds, over
RK4 step k, the value ``avg[k]`` returned by :meth:`NoiseProcess.sample_block`.
"""

from __future__ import annotations

import abc
import logging
import math
from functools import cache

import numpy as np

logger = logging.getLogger(__name__)

__all__ = ["NoiseProcess"]

#: Largest dt/τ0 for which the power series of :func:`exp_moment_integral` is used.
_SERIES_MAX = 1.0
#: Number of series terms beyond the leading one (the terms fall like (p ε)^n / n!).
_SERIES_TERMS = 60


class NoiseProcess(abc.ABC):
    """Stationary feed-in noise δP with correlation time ``tau0``.

    Subclasses are frozen dataclasses, validated at construction, with at least the
    fields ``sigma`` (stationary standard deviation of δP, pu) and ``tau0``
    (correlation time, s).

    Notes
    -----
    Every method is a pure function of its arguments and of the Generator state:
    the same ``(state, n_steps, dt, rng state)`` gives the same bits.
    """

    sigma: float
    tau0: float

    @abc.abstractmethod
    def stationary_cumulants(self, dt: float) -> dict[int, float]:
        """Exact stationary cumulants κ2, κ3, κ4 of the sampled point values δP.

        Parameters
        ----------
        dt : float
            Step (s) at which the sampler runs.

        Returns
        -------
        dict of int to float
            ``{2: κ2 (pu²), 3: κ3 (pu³), 4: κ4 (pu⁴)}`` of ``end[k]``.
        """

    @abc.abstractmethod
    def step_average_cumulants(self, dt: float) -> dict[int, float]:
        """Exact stationary cumulants κ2, κ3, κ4 of the held values ``avg[k]``.

        Parameters
        ----------
        dt : float
            Step (s).

        Returns
        -------
        dict of int to float
            ``{2: κ2 (pu²), 3: κ3 (pu³), 4: κ4 (pu⁴)}`` of ``avg[k]``.
        """

    @abc.abstractmethod
    def initial_state(self, n_streams: int, rng: np.random.Generator) -> np.ndarray:
        """Draw δP (pu) for ``n_streams`` independent streams, shape ``(n_streams,)``."""

    @abc.abstractmethod
    def sample_block(
        self, state: np.ndarray, n_steps: int, dt: float, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance ``n_steps`` steps of ``dt`` (s) from ``state`` (pu, shape ``(n_streams,)``).

        Returns
        -------
        avg : numpy.ndarray
            Shape ``(n_steps, n_streams)``: the value of δP (pu) to hold over step k.
        end : numpy.ndarray
            Shape ``(n_steps, n_streams)``: δP (pu) at the end of step k.
        new_state : numpy.ndarray
            ``end[-1]``, shape ``(n_streams,)``.
        """

    def standardized(self, dt: float) -> tuple[float, float]:
        """Standardized skewness a3 = κ3/κ2^1.5 and excess kurtosis a4 = κ4/κ2² of ``end``.

        Parameters
        ----------
        dt : float
            Step (s).

        Returns
        -------
        tuple of float
            ``(a3, a4)``, dimensionless.
        """
        return _standardize(self.stationary_cumulants(dt))

    def step_average_standardized(self, dt: float) -> tuple[float, float]:
        """Standardized skewness and excess kurtosis of the held values ``avg``."""
        return _standardize(self.step_average_cumulants(dt))

    def autocovariance(self, lags: np.ndarray | int, dt: float) -> np.ndarray:
        """Exact stationary autocovariance of ``end``: σ² e^{−|k| dt/τ0} (pu²).

        Parameters
        ----------
        lags : int or array of int
            Lags k in steps.
        dt : float
            Step (s).

        Returns
        -------
        numpy.ndarray
            Cov(end[j], end[j+k]) (pu²), `eq:2pcorr` at t = k dt.
        """
        dt = check_dt(dt)
        return self.sigma**2 * np.exp(-np.abs(np.asarray(lags, dtype=float)) * dt / self.tau0)


def _standardize(cumulants: dict[int, float]) -> tuple[float, float]:
    k2 = cumulants[2]
    return cumulants[3] / k2**1.5, cumulants[4] / k2**2


def check_positive(name: str, value: float) -> float:
    """Return ``float(value)``; raise ValueError naming ``name`` unless finite and > 0."""
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return value


def check_in_range(name: str, value: float, low: float, high: float) -> float:
    """Return ``float(value)``; raise ValueError naming ``name`` unless low <= value <= high."""
    value = float(value)
    if not (math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name} must lie in [{low}, {high}], got {value!r}")
    return value


def check_dt(dt: float) -> float:
    """Validate a step dt (s)."""
    return check_positive("dt", dt)


def check_block(state: np.ndarray, n_steps: int) -> tuple[np.ndarray, int]:
    """Validate a state vector and a number of steps for ``sample_block``."""
    state = np.asarray(state, dtype=np.float64)
    if state.ndim != 1 or state.size == 0:
        raise ValueError(f"state must have shape (n_streams,), got shape {state.shape}")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    return state, int(n_steps)


def check_streams(n_streams: int) -> int:
    """Validate a number of streams."""
    if int(n_streams) != n_streams or n_streams < 1:
        raise ValueError(f"n_streams must be an integer >= 1, got {n_streams!r}")
    return int(n_streams)


@cache
def _series_coefficients(p: int) -> tuple[float, ...]:
    """Coefficients c_n of F_p(ε) = Σ_{n>p} c_n ε^n (exact integers, then divided by n!)."""
    coefficients = []
    for n in range(p + 1, p + 1 + _SERIES_TERMS):
        s = sum(math.comb(p, j) * (-1) ** j * j ** (n - 1) for j in range(p + 1))
        coefficients.append((-1) ** (n + 1) * s / math.factorial(n))
    return tuple(coefficients)


def exp_moment_integral(p: int, eps: float) -> float:
    """F_p(ε) = ∫_0^ε (1 − e^{−w})^p dw, accurate to rounding for all ε > 0.

    Parameters
    ----------
    p : int
        Power, p >= 1.
    eps : float
        Upper limit ε = dt/τ0 (dimensionless).

    Returns
    -------
    float
        F_p(ε) ~ ε^{p+1}/(p+1) for small ε, ~ ε for large ε.

    Notes
    -----
    For ε <= 1 the power series F_p(ε) = Σ_{n>p} (−1)^{n+1} S(p, n−1) ε^n / n!, with
    S(p, m) = Σ_j C(p, j) (−1)^j j^m, avoids the cancellation of the binomial closed
    form ε + Σ_{j>=1} C(p, j) (−1)^j (1 − e^{−jε})/j, used for ε > 1.
    """
    if eps <= _SERIES_MAX:
        coefficients = _series_coefficients(p)
        return math.fsum(c * eps ** (p + 1 + i) for i, c in enumerate(coefficients))
    terms = [eps] + [
        math.comb(p, j) * (-1) ** j * (-math.expm1(-j * eps)) / j for j in range(1, p + 1)
    ]
    return math.fsum(terms)


def one_minus_relaxation(eps: float) -> float:
    """1 − (1 − e^{−ε})/ε, the drift response of the step average, stable for small ε."""
    if eps <= _SERIES_MAX:
        return math.fsum(
            (-1) ** (n + 1) * eps**n / math.factorial(n + 1) for n in range(1, _SERIES_TERMS)
        )
    return 1.0 + math.expm1(-eps) / eps
