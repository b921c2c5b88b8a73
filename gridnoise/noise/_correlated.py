"""Spatially correlated feed-in: a common factor shared by every source.

``δP_s(t) = √ρ·C(t) + √(1−ρ)·I_s(t)``: C and every I_s are independent copies of one
component process (same τ0 and σ) whose standardized cumulants are
``ã_p = a_p / (ρ^{p/2} + (1−ρ)^{p/2})``, so that each δP_s has the configured σ, a3, a4
and ``corr(δP_s, δP_r) = ρ`` for s ≠ r, at every lag (same τ0: the cross-covariance is
ρ σ² e^{−|t−t'|/τ0}).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ._base import NoiseProcess, check_dt
from ._levy import LevyNoise
from ._lognormal import LognormalNoise, xi_cumulants

__all__ = ["CommonFactorNoise", "component_scale"]


def component_scale(p: int, correlation: float) -> float:
    """``ρ^{p/2} + (1−ρ)^{p/2}`` = κ_p(δP_s) / κ_p(component); exactly 1 for p = 2."""
    if p == 2:
        return 1.0
    return correlation ** (p / 2.0) + (1.0 - correlation) ** (p / 2.0)


@dataclass(frozen=True)
class CommonFactorNoise:
    r"""Feed-in of M sources sharing a common factor: δP_s = √ρ C + √(1−ρ) I_s.

    Parameters
    ----------
    component : NoiseProcess
        The law of C and of every I_s (σ in pu, τ0 in s, standardized cumulants ã_p).
    correlation : float
        ρ, 0 < ρ < 1: the correlation coefficient of any two sources' feed-in.

    Notes
    -----
    The held step values mix linearly (the step average of a sum is the sum of the step
    averages), so :meth:`mix` of the components' held values is exactly the held value
    of δP_s. Streams: the I_s come from the same child seeds as independent sources
    (child q for source q), C from child M (:class:`gridnoise.dynamics` ``NoiseStream``).

    Examples
    --------
    >>> noise = CommonFactorNoise.levy(0.3, sigma=0.1, skewness=0.5, kurtosis=1.0, tau0=2.0)
    >>> round(noise.component.skewness * component_scale(3, 0.3), 12)
    0.5
    """

    component: NoiseProcess
    correlation: float

    def __post_init__(self) -> None:
        rho = float(self.correlation)
        if not (math.isfinite(rho) and 0.0 < rho < 1.0):
            raise ValueError(f"correlation must lie in (0, 1), got {self.correlation!r}")
        object.__setattr__(self, "correlation", rho)

    @classmethod
    def of(cls, kind: str, correlation: float, **parameters: float) -> CommonFactorNoise:
        """:meth:`levy` or :meth:`lognormal` by the noise model's name (``make_noise``'s)."""
        builders = {"levy": cls.levy, "lognormal": cls.lognormal}
        if str(kind) not in builders:
            raise ValueError(f"noise kind must be one of {', '.join(builders)}, got {kind!r}")
        return builders[str(kind)](correlation, **parameters)

    @classmethod
    def levy(
        cls,
        correlation: float,
        *,
        sigma: float,
        skewness: float,
        kurtosis: float,
        tau0: float,
        gaussian_fraction: float = 0.0,
    ) -> CommonFactorNoise:
        """Lévy-driven components whose mixture δP_s has σ, a3 = ``skewness``, a4 = ``kurtosis``.

        Raises
        ------
        ValueError
            If ``(ã3, ã4)`` lies outside the region ``ã3² <= (8/9) ã4 (1 − w0)`` that a
            Lévy-driven OU process reaches (:class:`LevyNoise`): ``ã3²/ã4 >= a3²/a4``,
            so a marginal near the bound can be out of reach once ρ > 0.
        """
        rho = float(correlation)
        a3 = float(skewness) / component_scale(3, rho)
        a4 = float(kurtosis) / component_scale(4, rho)
        try:
            component = LevyNoise(
                sigma=sigma, skewness=a3, kurtosis=a4, tau0=tau0,
                gaussian_fraction=gaussian_fraction,
            )  # fmt: skip
        except ValueError as exc:
            raise ValueError(
                f"correlation {rho:g} with skewness {skewness!r}, kurtosis {kurtosis!r} needs "
                f"components with ã3 = {a3:.4g}, ã4 = {a4:.4g}, which no Lévy-driven OU "
                f"process reaches ({exc})"
            ) from None
        return cls(component=component, correlation=rho)

    @classmethod
    def lognormal(
        cls, correlation: float, *, sigma: float, log_std: float, asymmetry: float, tau0: float
    ) -> CommonFactorNoise:
        """The paper's recursion for C and every I_s, innovations ξ' with
        ``κ_p(ξ') = κ_p(ξ) / (ρ^{p/2} + (1−ρ)^{p/2})``, ξ the configured (``log_std``,
        ``asymmetry``) innovation: δP_s's innovation √ρ ξ'_C + √(1−ρ) ξ'_I then has ξ's
        variance, κ3 and κ4, so δP_s has the σ, a3, a4 of the uncorrelated recursion at
        every dt (its innovations are no longer log-normal, their cumulants p >= 5 differ).

        Raises
        ------
        ValueError
            If no log-normal innovation (0 < g <= 3, |b| <= 1) has those κ3, κ4.
        """
        rho = float(correlation)
        g, b = _lognormal_component(float(log_std), float(asymmetry), rho)
        component = LognormalNoise(sigma=sigma, log_std=g, asymmetry=b, tau0=tau0)
        return cls(component=component, correlation=rho)

    @property
    def sigma(self) -> float:
        """Stationary standard deviation of every δP_s (pu)."""
        return self.component.sigma

    @property
    def tau0(self) -> float:
        """Correlation time (s) of every component, hence of δP_s."""
        return self.component.tau0

    @property
    def rates(self) -> dict[int, float]:
        """Cumulant rates {p: c_p} (pu^p/s) of each δP_s's driver: the component's scaled."""
        rates = self.component.rates  # type: ignore[attr-defined]
        return {p: c * component_scale(p, self.correlation) for p, c in rates.items()}

    def stationary_cumulants(self, dt: float) -> dict[int, float]:
        """Stationary κ2, κ3, κ4 of each source's sampled δP_s (pu^p)."""
        return self._marginal(self.component.stationary_cumulants(dt))

    def step_average_cumulants(self, dt: float) -> dict[int, float]:
        """Stationary κ2, κ3, κ4 of each source's held values (pu^p)."""
        return self._marginal(self.component.step_average_cumulants(dt))

    def mix(self, independent: np.ndarray, common: np.ndarray) -> np.ndarray:
        """δP = √(1−ρ) I + √ρ C (pu).

        Parameters
        ----------
        independent : ndarray, shape (n_steps, M, R)
            Held values of the I_s.
        common : ndarray, shape (n_steps, R)
            Held values of C.
        """
        rho = self.correlation
        return math.sqrt(1.0 - rho) * independent + math.sqrt(rho) * common[:, None, :]

    def sample_source(self, n_steps: int, dt: float, rng: np.random.Generator) -> np.ndarray:
        """``n_steps`` held values (pu) of one source's δP_s from a stationary start.

        Draw order: I's initial state, C's, then I's block and C's block, from ``rng``.
        """
        comp = self.component
        dt = check_dt(dt)
        states = [comp.initial_state(1, rng) for _ in range(2)]
        independent, common = (comp.sample_block(x, n_steps, dt, rng)[0] for x in states)
        return self.mix(independent[:, None, :], common)[:, 0, 0]

    def _marginal(self, kappa: dict[int, float]) -> dict[int, float]:
        return {p: k * component_scale(p, self.correlation) for p, k in kappa.items()}


@lru_cache(maxsize=64)
def _lognormal_component(log_std: float, asymmetry: float, rho: float) -> tuple[float, float]:
    """(g', b') of the components' innovations (:meth:`CommonFactorNoise.lognormal`)."""
    k3, k4 = xi_cumulants(log_std, asymmetry)
    k3, k4 = k3 / component_scale(3, rho), k4 / component_scale(4, rho)
    # LognormalNoise.matching solves kappa_p(xi) = a_p q_p, q_p = (1 - e^{-p eps}) /
    # (1 - e^{-2 eps})^{p/2} at dt/tau0 = eps: give it a_p = kappa_p / q_p (any eps)
    eps = 1.0
    q3 = -math.expm1(-3.0 * eps) / (-math.expm1(-2.0 * eps)) ** 1.5
    q4 = -math.expm1(-4.0 * eps) / (-math.expm1(-2.0 * eps)) ** 2
    try:
        fit = LognormalNoise.matching(1.0, k3 / q3, k4 / q4, tau0=1.0, dt=eps)
    except ValueError:
        raise ValueError(
            f"correlation {rho:g} with log_std {log_std!r}, asymmetry {asymmetry!r} needs "
            f"component innovations with kappa3 = {k3:.4g}, kappa4 = {k4:.4g}, which no "
            "log-normal innovation reaches"
        ) from None
    return fit.log_std, fit.asymmetry
