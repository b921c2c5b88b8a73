"""Ornstein–Uhlenbeck process driven by a Lévy process (Gaussian part + compound Poisson)."""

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
    exp_moment_integral,
    one_minus_relaxation,
)

logger = logging.getLogger(__name__)

__all__ = ["LevyNoise"]

#: Horizon, in units of τ0, of the exact run from δP = 0 that draws the initial state.
_INITIAL_HORIZON = 20.0


@dataclass(frozen=True)
class LevyNoise(NoiseProcess):
    r"""OU feed-in noise driven by a Lévy process, with dt-independent σ, a3, a4.

    dδP = −δP/τ0 dt + dL_t, where L is a Brownian motion of variance rate g plus a
    compensated compound-Poisson process of intensity λ and jump sizes J. With the
    cumulant rates c_p of L (κ_p(L_t) = c_p t), the stationary cumulants are
    κ_p(δP) = c_p τ0 / p, and the multi-time cumulants are
    κ(δP(t_1), …, δP(t_p)) = (c_p τ0/p) exp(−Σ_i (t_i − min_j t_j)/τ0):
    for p = 2 the paper's `eq:2pcorr`; for p >= 3 *not* the paper's ansatz
    `eq:3pcorr`, `eq:4pcorr` (∏_{m<n} e^{−|t_m − t_n|/τ0}), which no OU process with
    independent increments has (the two agree only when τ0 ≫ the times involved).

    Parameters
    ----------
    sigma : float
        Stationary standard deviation σ of δP (pu), > 0.
    skewness : float
        Standardized skewness a3 = κ3/κ2^1.5 of δP (dimensionless).
    kurtosis : float
        Excess kurtosis a4 = κ4/κ2² of δP (dimensionless), >= 0;
        ``skewness = kurtosis = 0`` is the Gaussian OU process.
    tau0 : float
        Correlation time τ0 (s), > 0.
    gaussian_fraction : float, optional
        Share w0 of the variance rate c2 carried by the Brownian part (default 0).
        Must satisfy a3² <= (8/9) a4 (1 − w0); ignored (set to 1) when a4 = 0.

    Raises
    ------
    ValueError
        If a parameter lies outside its range, in particular outside the region
        a3² <= (8/9) a4 (1 − w0) that a Lévy-driven OU process can reach.

    Notes
    -----
    *Cumulant rates* (:attr:`rates`): c2 = 2σ²/τ0, c3 = 3 a3 σ³/τ0, c4 = 4 a4 σ⁴/τ0.

    *Reachable region.* The jump part has c_p = λ E[J^p] = ∫ J^p ν(dJ); by
    Cauchy–Schwarz (∫J³ν)² <= ∫J²ν ∫J⁴ν <= c2 c4, i.e. 9 a3² <= 8 a4. Equivalently
    μ(dJ) = J² ν(dJ)/c2 (plus mass w0 at J = 0 for the Brownian part) is a probability
    law with mean c3/c2 = (3/2) a3 σ and second moment c4/c2 = 2 a4 σ²; any such law
    defines a driver.

    *Jump law (closed form).* Jumps of one magnitude H, upwards with probability
    p₊ and downwards with 1 − p₊ (a two-point law at ±H, all moments finite):

    - Brownian variance rate g = w0 c2 = 2 w0 σ²/τ0,
    - H = σ √(2 a4 / (1 − w0)),
    - λ = (1 − w0)² / (a4 τ0),
    - p₊ = (1 + a3 / √((8/9) a4 (1 − w0))) / 2,
    - drift −λ E[J] = −λ H (2p₊ − 1) so that ⟨δP⟩ = 0.

    This covers the whole region a3² <= (8/9) a4, a4 > 0, boundary included
    (p₊ ∈ {0, 1}: one-sided jumps), plus the Gaussian point a3 = a4 = 0. With
    w0 = 0 (default) it is the unique driver with the smallest sixth cumulant,
    c6 = c4²/c2 (Jensen: ∫x⁴μ >= (∫x²μ)², equality iff |J| is constant). The cost is
    λ dt = (1 − w0)² dt/(a4 τ0) jumps per step and stream; for small a4 a Brownian
    share w0 > 0 reduces it at the price of larger, rarer jumps.

    *Exact update.* Over a step of length dt (ε = dt/τ0, ρ = e^{−ε}) from x:
    end = ρ x + G_e + Σ J e^{−v/τ0} + b τ0 (1 − ρ) and
    avg = x (1 − ρ)/ε + G_a + Σ J (1 − e^{−v/τ0})/ε + b τ0 (1 − (1 − ρ)/ε), where v is
    the time from each jump to the end of the step (uniform, Poisson(λ dt) jumps) and
    (G_e, G_a) are jointly Gaussian with Var G_e = g τ0 (1 − ρ²)/2,
    Cov = g τ0 (1 − ρ)²/(2ε), Var G_a = g τ0 F_2(ε)/ε², F_p(ε) = ∫_0^ε (1 − e^{−w})^p dw.
    Holding ``avg`` (the step average) keeps dt >= τ0 exact: the integrated noise is
    the exact integral of δP whatever dt/τ0.

    Examples
    --------
    >>> noise = LevyNoise(sigma=0.1, skewness=-0.15, kurtosis=0.4, tau0=10.0)
    >>> [round(v, 12) for v in noise.standardized(dt=0.01)]
    [-0.15, 0.4]
    """

    sigma: float
    skewness: float
    kurtosis: float
    tau0: float
    gaussian_fraction: float = 0.0

    def __post_init__(self) -> None:
        sigma = check_positive("sigma", self.sigma)
        tau0 = check_positive("tau0", self.tau0)
        a3 = float(self.skewness)
        a4 = float(self.kurtosis)
        if not math.isfinite(a3):
            raise ValueError(f"skewness must be finite, got {a3!r}")
        if not (math.isfinite(a4) and a4 >= 0.0):
            raise ValueError(
                f"kurtosis must be finite and >= 0 (a Lévy-driven OU process has "
                f"a4 = c4 τ0/(4σ⁴) >= 0), got {a4!r}"
            )
        w0 = check_in_range("gaussian_fraction", self.gaussian_fraction, 0.0, 1.0)
        if a4 == 0.0:
            if a3 != 0.0:
                raise ValueError(
                    f"skewness must be 0 when kurtosis is 0 (bound skewness**2 <= "
                    f"(8/9)*kurtosis), got skewness={a3!r}"
                )
            w0 = 1.0
        elif w0 == 1.0:
            raise ValueError(
                f"gaussian_fraction must be < 1 when kurtosis > 0 (the jumps carry the "
                f"kurtosis), got kurtosis={a4!r}"
            )
        elif a3 * a3 > (8.0 / 9.0) * a4 * (1.0 - w0) * (1.0 + 1e-12):
            raise ValueError(
                f"(skewness, kurtosis) = ({a3!r}, {a4!r}) is outside the region a Lévy-driven "
                f"OU process reaches with gaussian_fraction={w0!r}: need skewness**2 <= "
                f"(8/9)*kurtosis*(1 - gaussian_fraction) "
                f"(Cauchy–Schwarz bound skewness**2 <= (8/9)*kurtosis, kurtosis > 0)"
            )
        for name, value in (
            ("sigma", sigma),
            ("skewness", a3),
            ("kurtosis", a4),
            ("tau0", tau0),
            ("gaussian_fraction", w0),
        ):
            object.__setattr__(self, name, value)

    @property
    def rates(self) -> dict[int, float]:
        """Cumulant rates {p: c_p} of the driving Lévy process, κ_p(L_t) = c_p t (pu^p/s)."""
        s, t = self.sigma, self.tau0
        return {2: 2 * s**2 / t, 3: 3 * self.skewness * s**3 / t, 4: 4 * self.kurtosis * s**4 / t}

    @property
    def gaussian_rate(self) -> float:
        """Variance rate g of the Brownian part (pu²/s)."""
        return self.gaussian_fraction * self.rates[2]

    @property
    def jump_rate(self) -> float:
        """Jump intensity λ (1/s); 0 for the Gaussian process."""
        if self.kurtosis == 0.0:
            return 0.0
        return (1.0 - self.gaussian_fraction) ** 2 / (self.kurtosis * self.tau0)

    @property
    def jump_size(self) -> float:
        """Jump magnitude H (pu); every jump is +H or −H."""
        if self.kurtosis == 0.0:
            return 0.0
        return self.sigma * math.sqrt(2.0 * self.kurtosis / (1.0 - self.gaussian_fraction))

    @property
    def up_probability(self) -> float:
        """Probability p₊ that a jump is +H."""
        if self.kurtosis == 0.0:
            return 0.5
        bound = math.sqrt((8.0 / 9.0) * self.kurtosis * (1.0 - self.gaussian_fraction))
        return min(1.0, max(0.0, 0.5 * (1.0 + self.skewness / bound)))

    @property
    def drift(self) -> float:
        """Compensating drift b = −λ E[J] of L (pu/s)."""
        return -self.jump_rate * self.jump_size * (2.0 * self.up_probability - 1.0)

    def stationary_cumulants(self, dt: float) -> dict[int, float]:
        """Exact stationary κ2, κ3, κ4 of δP (pu^p): c_p τ0/p = σ², a3 σ³, a4 σ⁴, for any dt."""
        check_dt(dt)
        return {p: c * self.tau0 / p for p, c in self.rates.items()}

    def step_average_cumulants(self, dt: float) -> dict[int, float]:
        """Exact stationary κ2, κ3, κ4 of the step average (1/dt) ∫_step δP dt (pu^p).

        Notes
        -----
        avg = ∫ K(s) dL_s, so κ_p = c_p ∫ K^p ds
        = c_p τ0 ε^{−p} [(1 − ρ)^p/p + F_p(ε)], ε = dt/τ0, ρ = e^{−ε}; it tends to
        c_p τ0/p for ε → 0 and to c_p dt^{1−p} τ0^p for ε → ∞ (white noise).
        """
        eps = check_dt(dt) / self.tau0
        one_m_rho = -math.expm1(-eps)
        return {
            p: c * self.tau0 * ((one_m_rho / eps) ** p / p + exp_moment_integral(p, eps) / eps**p)
            for p, c in self.rates.items()
        }

    def initial_state(self, n_streams: int, rng: np.random.Generator) -> np.ndarray:
        """Draw δP from the stationary law (pu), shape ``(n_streams,)``.

        Notes
        -----
        The Brownian part is drawn from its exact stationary law N(0, g τ0/2); the jump
        part is the exact end point of one step of 20 τ0 from 0, which differs from the
        stationary law only by a neglected term of relative size e^{−20} in δP
        (e^{−40} in κ2). Costs Poisson(20 (1 − w0)²/a4) jumps per stream.
        """
        n_streams = check_streams(n_streams)
        x = np.zeros(n_streams)
        if self.gaussian_rate > 0.0:
            x += math.sqrt(self.gaussian_rate * self.tau0 / 2.0) * rng.standard_normal(n_streams)
        if self.jump_rate > 0.0:
            horizon = _INITIAL_HORIZON * self.tau0
            jump_end, _ = self._jumps(n_streams, horizon, rng)
            x += jump_end + self.drift * self.tau0 * (-math.expm1(-_INITIAL_HORIZON))
        return x

    def sample_block(
        self, state: np.ndarray, n_steps: int, dt: float, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance ``n_steps`` exact steps of ``dt`` (s); see :class:`NoiseProcess`.

        Notes
        -----
        Draw order: standard normals (2, n_steps, n_streams) if g > 0; then Poisson
        counts, jump signs and jump times for all steps and streams at once. The
        recursion end[k] = ρ end[k−1] + innovation[k] runs in ``scipy.signal.lfilter``.
        """
        x0, n_steps = check_block(state, n_steps)
        eps = check_dt(dt) / self.tau0
        shape = (n_steps, x0.size)
        one_m_rho = -math.expm1(-eps)
        inn_end = np.full(shape, self.drift * self.tau0 * one_m_rho)
        inn_avg = np.full(shape, self.drift * self.tau0 * one_minus_relaxation(eps))
        if self.gaussian_rate > 0.0:
            z = rng.standard_normal((2, *shape))
            a, b, c = self._gaussian_factors(eps)
            inn_end += a * z[0]
            inn_avg += b * z[0] + c * z[1]
        if self.jump_rate > 0.0:
            jump_end, jump_avg = self._jumps(x0.size * n_steps, dt, rng)
            inn_end += jump_end.reshape(shape)
            inn_avg += jump_avg.reshape(shape)
        rho = math.exp(-eps)
        from scipy.signal import lfilter  # imported here: reading a config needs no scipy

        end, _ = lfilter([1.0], [1.0, -rho], inn_end, axis=0, zi=(rho * x0)[None, :])
        start = np.concatenate([x0[None, :], end[:-1]], axis=0)
        avg = start * (one_m_rho / eps) + inn_avg
        return avg, end, end[-1].copy()

    def _gaussian_factors(self, eps: float) -> tuple[float, float, float]:
        """Cholesky factors (a, b, c): G_e = a Z1, G_a = b Z1 + c Z2 (pu)."""
        g_tau = self.gaussian_rate * self.tau0
        one_m_rho = -math.expm1(-eps)
        var_end = 0.5 * g_tau * (-math.expm1(-2.0 * eps))
        cov = 0.5 * g_tau * one_m_rho**2 / eps
        var_avg = g_tau * exp_moment_integral(2, eps) / eps**2
        a = math.sqrt(var_end)
        b = cov / a
        return a, b, math.sqrt(max(var_avg - b * b, 0.0))

    def _jumps(
        self, n_cells: int, length: float, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Jump contributions to (end, average) of ``n_cells`` intervals of ``length`` (s)."""
        counts = rng.poisson(self.jump_rate * length, size=n_cells)
        total = int(counts.sum())
        sizes = np.where(rng.random(total) < self.up_probability, self.jump_size, -self.jump_size)
        to_end = rng.random(total) * (length / self.tau0)
        cell = np.repeat(np.arange(n_cells), counts)
        jump_end = np.bincount(cell, weights=sizes * np.exp(-to_end), minlength=n_cells)
        weights_avg = sizes * (-np.expm1(-to_end)) * (self.tau0 / length)
        jump_avg = np.bincount(cell, weights=weights_avg, minlength=n_cells)
        return jump_end, jump_avg
