"""The reference paper's noise: a discrete OU recursion with log-normal innovations."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ._base import (
    NoiseProcess,
    check_block,
    check_dt,
    check_in_range,
    check_positive,
    check_streams,
)

logger = logging.getLogger(__name__)

__all__ = ["LognormalNoise", "xi_cumulants"]

#: Largest log-scale g accepted (κ4(ξ) ~ e^{16 g²} is already ~ 1e62 there).
_MAX_LOG_STD = 3.0


def xi_cumulants(log_std: float, asymmetry: float) -> tuple[float, float]:
    """Skewness κ3(ξ) and excess kurtosis κ4(ξ) of the standardized innovation ξ.

    Parameters
    ----------
    log_std : float
        Standard deviation g of log|ξ'| (dimensionless), > 0.
    asymmetry : float
        b = P(S = +1) − P(S = −1) ∈ [−1, 1].

    Returns
    -------
    tuple of float
        ``(κ3(ξ), κ4(ξ))``; ξ has mean 0 and variance 1, so these are its third and
        fourth cumulants.

    Notes
    -----
    With w = e^{g²}, u = w − 1 and δ = b² − 1 <= 0,
    κ3(ξ) = b [u²(u + 3) + 2δ] / (u − δ)^{3/2} and
    κ4(ξ) = [u³(w³ + 3w² + 6w + 6) − 4δ(u²(u + 3) + 1) − 6δ²] / (u − δ)²,
    written without cancellation at small g. b = 1 is the log-normal law,
    κ3 = (w + 2)√(w − 1), κ4 = w⁴ + 2w³ + 3w² − 6; b = 0 is symmetric, κ4 = w⁴ − 3.
    """
    g2 = float(log_std) ** 2
    b = float(asymmetry)
    u = math.expm1(g2)
    w = u + 1.0
    delta = b * b - 1.0
    k3 = b * (u * u * (u + 3.0) + 2.0 * delta) / (u - delta) ** 1.5
    num4 = u**3 * (w**3 + 3 * w**2 + 6 * w + 6) - 4 * delta * (u * u * (u + 3) + 1) - 6 * delta**2
    return k3, num4 / (u - delta) ** 2


@dataclass(frozen=True)
class LognormalNoise(NoiseProcess):
    r"""The reference paper's feed-in noise (Supplement, `eq:noise`), for reproduction.

    The discrete Ornstein–Uhlenbeck recursion δP_{n+1} = ρ δP_n + σ_ξ √dt ξ_n,
    ρ = e^{−dt/τ0}, with i.i.d. standardized, partially de-symmetrized log-normal
    innovations

    ξ = (S e^{g Z} − b e^{g²/2}) / √(e^{g²}(e^{g²} − b²)),

    Z ~ N(0, 1) and an independent sign S = ±1 with P(S = +1) = (1 + b)/2. b = 0 is
    the symmetrized log-normal ±e^{gZ}, b = ±1 the (mirrored) log-normal; |b| < 1
    de-symmetrizes it partially. ξ has mean 0 and variance 1, and cumulants given by
    :func:`xi_cumulants`. The amplitude σ_ξ = σ √((1 − ρ²)/dt) (pu/√s, the paper's
    δP0) keeps the stationary variance at σ² for every dt.

    Parameters
    ----------
    sigma : float
        Stationary standard deviation σ of δP (pu), > 0.
    log_std : float
        Log-scale g of the innovations (dimensionless), 0 < g <= 3.
    asymmetry : float
        Sign bias b of the innovations, −1 <= b <= 1. The skewness has the sign of
        b [u²(u + 3) − 2(1 − b²)], u = e^{g²} − 1 (:func:`xi_cumulants`): a mostly
        positive sign with small g skews to the left.
    tau0 : float
        Correlation time τ0 (s), > 0.

    Notes
    -----
    The stationary cumulants depend on dt:
    κ_p(δP) = σ_ξ^p dt^{p/2} κ_p(ξ)/(1 − ρ^p) = σ^p (1 − ρ²)^{p/2} κ_p(ξ)/(1 − ρ^p),
    so a3 ≈ (2√2/3) κ3(ξ) (dt/τ0)^{1/2} and a4 ≈ κ4(ξ) dt/τ0 vanish for dt ≪ τ0:
    :meth:`standardized` reports what a given dt produces. The autocovariance is
    σ² ρ^{|k|}, exact; the multi-time cumulants are
    κ(δP_{k_1}, …, δP_{k_p}) = κ_p(δP) ρ^{Σ_i (k_i − min_j k_j)}, the discrete form
    of the Lévy-driven OU structure (see :class:`LevyNoise`), not `eq:3pcorr`. The held value (``avg[k]``) is the discrete value δP_k at the
    *start* of step k, constant over the step: the paper's scheme (piecewise-constant
    noise in a standard RK4), not a step average.

    Examples
    --------
    >>> noise = LognormalNoise(sigma=0.1, log_std=0.5, asymmetry=-0.5, tau0=1.0)
    >>> a3, a4 = noise.standardized(dt=0.01)
    >>> bool(abs(a3) < 0.1 and abs(a4) < 0.1)
    True
    """

    sigma: float
    log_std: float
    asymmetry: float
    tau0: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma", check_positive("sigma", self.sigma))
        object.__setattr__(self, "tau0", check_positive("tau0", self.tau0))
        log_std = check_positive("log_std", self.log_std)
        check_in_range("log_std", log_std, 0.0, _MAX_LOG_STD)
        object.__setattr__(self, "log_std", log_std)
        asymmetry = check_in_range("asymmetry", self.asymmetry, -1.0, 1.0)
        object.__setattr__(self, "asymmetry", asymmetry)

    @classmethod
    def matching(
        cls, sigma: float, skewness: float, kurtosis: float, tau0: float, dt: float
    ) -> LognormalNoise:
        """The noise whose δP has skewness a3 and excess kurtosis a4 at step ``dt``.

        Parameters
        ----------
        sigma : float
            Stationary standard deviation of δP (pu).
        skewness, kurtosis : float
            Target a3, a4 of δP at step ``dt`` (e.g. the values the paper reports).
        tau0, dt : float
            Correlation time and step (s).

        Returns
        -------
        LognormalNoise
            With (g, b) solving κ3(ξ) = a3/r3, κ4(ξ) = a4/r4,
            r_p = (1 − ρ²)^{p/2}/(1 − ρ^p). The map (g, b) → (κ3, κ4) is not
            one-to-one; the solution with the largest g is returned (the log-normal
            shape carries the tails; the other branch is g → 0, |b| → 1, a biased coin).

        Raises
        ------
        ValueError
            If no (g, b) in (0, 3] × [−1, 1] reproduces the targets.
        """
        eps = check_dt(dt) / check_positive("tau0", tau0)
        one_m_rho2 = -math.expm1(-2.0 * eps)
        k3 = skewness * -math.expm1(-3.0 * eps) / one_m_rho2**1.5
        k4 = kurtosis * -math.expm1(-4.0 * eps) / one_m_rho2**2

        def residual(p: np.ndarray) -> list[float]:
            c3, c4 = xi_cumulants(p[0], p[1])
            return [(c3 - k3) / (1.0 + abs(k3)), (c4 - k4) / (1.0 + abs(k4))]

        from scipy.optimize import least_squares  # imported here: a config needs no scipy

        best = None
        for g0 in (0.05, 0.2, 0.5, 1.0, 1.5, 2.0):
            for b0 in (-0.9, -0.5, 0.0, 0.5, 0.9):
                fit = least_squares(
                    residual, [g0, b0], bounds=([1e-4, -1.0], [_MAX_LOG_STD, 1.0]),
                    xtol=1e-15, ftol=1e-15, gtol=1e-15,
                )  # fmt: skip
                if max(abs(v) for v in fit.fun) < 1e-10 and (best is None or fit.x[0] > best[0]):
                    best = fit.x
        if best is None:
            raise ValueError(
                f"no log-normal innovation reaches skewness={skewness!r}, kurtosis={kurtosis!r} "
                f"at dt/tau0={eps!r} (needs kappa3(xi)={k3:.4g}, kappa4(xi)={k4:.4g})"
            )
        return cls(sigma=sigma, log_std=float(best[0]), asymmetry=float(best[1]), tau0=tau0)

    @property
    def xi_cumulants(self) -> tuple[float, float]:
        """``(κ3(ξ), κ4(ξ))`` of the standardized innovations (dimensionless)."""
        return xi_cumulants(self.log_std, self.asymmetry)

    def innovation_scale(self, dt: float) -> float:
        """σ_ξ = σ √((1 − ρ²)/dt) (pu/√s), the paper's δP0, at step ``dt`` (s)."""
        eps = check_dt(dt) / self.tau0
        return self.sigma * math.sqrt(-math.expm1(-2.0 * eps) / dt)

    def stationary_cumulants(self, dt: float) -> dict[int, float]:
        """Exact stationary κ2, κ3, κ4 of δP_n at step ``dt`` (s), in pu^p."""
        eps = check_dt(dt) / self.tau0
        k3, k4 = self.xi_cumulants
        one_m_rho2 = -math.expm1(-2.0 * eps)
        return {
            2: self.sigma**2,
            3: self.sigma**3 * one_m_rho2**1.5 * k3 / -math.expm1(-3.0 * eps),
            4: self.sigma**4 * one_m_rho2**2 * k4 / -math.expm1(-4.0 * eps),
        }

    def step_average_cumulants(self, dt: float) -> dict[int, float]:
        """Cumulants of the held values: the same as :meth:`stationary_cumulants`."""
        return self.stationary_cumulants(dt)

    def initial_state(self, n_streams: int, rng: np.random.Generator) -> np.ndarray:
        """Draw δP_0 ~ N(0, σ²) (pu), shape ``(n_streams,)``.

        Notes
        -----
        The variance is the stationary one, the higher cumulants are not (the
        stationary law depends on dt, which this method does not know): after n steps
        κ_p differs from its stationary value by the factor ρ^{pn}, so a burn-in of a
        few τ0 relaxes it.
        """
        return self.sigma * rng.standard_normal(check_streams(n_streams))

    def sample_block(
        self, state: np.ndarray, n_steps: int, dt: float, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance ``n_steps`` steps of the recursion; see :class:`NoiseProcess`.

        Notes
        -----
        Draw order: Z (n_steps, n_streams) normals, then the signs' uniforms.
        ``avg[k]`` = δP_k (start of step k, ``avg[0] = state``), ``end[k]`` = δP_{k+1}.
        """
        x0, n_steps = check_block(state, n_steps)
        eps = check_dt(dt) / self.tau0
        xi = self.sample_xi((n_steps, x0.size), rng)
        rho = math.exp(-eps)
        innovations = self.sigma * math.sqrt(-math.expm1(-2.0 * eps)) * xi
        from scipy.signal import lfilter  # imported here: reading a config needs no scipy

        end, _ = lfilter([1.0], [1.0, -rho], innovations, axis=0, zi=(rho * x0)[None, :])
        avg = np.concatenate([x0[None, :], end[:-1]], axis=0)
        return avg, end, end[-1].copy()

    def sample_xi(self, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
        """Draw standardized innovations ξ (mean 0, variance 1) of the given shape."""
        g, b = self.log_std, self.asymmetry
        z = rng.standard_normal(shape)
        sign = np.where(rng.random(shape) < 0.5 * (1.0 + b), 1.0, -1.0)
        u = math.expm1(g * g)
        scale = math.sqrt((u + 1.0) * (u + (1.0 - b * b)))
        return (sign * np.exp(g * z) - b * math.sqrt(u + 1.0)) / scale
