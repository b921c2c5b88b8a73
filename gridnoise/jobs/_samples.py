"""How many independent samples a noise sweep's jobs get, and whether that is enough.

Every node of one job sees the same noise realisation, so a job's standardized cumulants
are estimated from about ``n_eff = R (duration − burn_in) / max(τ0, t_slow)`` independent
samples: ``R`` realisations, each decorrelating over the longer of the noise correlation
time τ0 and the slowest relaxation time ``t_slow`` of the linearised swing dynamics
(:func:`gridnoise.dynamics.slowest_relaxation`). For a near-Gaussian statistic the
standard errors are ``sqrt(6/n_eff)`` (skewness) and ``sqrt(24/n_eff)`` (excess
kurtosis); heavier tails make them larger. ``gridnoise run`` warns, one line per inertia
profile and τ0, when these exceed a quarter of the injected a3, a4 — the largest value a
node can show (one source, long τ0) — or when ``n_eff < MIN_SAMPLES``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gridnoise.config import SweepConfig
from gridnoise.jobs._context import JobContext

__all__ = ["MIN_SAMPLES", "SampleBudget", "sample_budgets"]

#: Fewer effective samples than this always get a warning (even for Gaussian noise).
MIN_SAMPLES = 100

#: The expected standard error must stay below this fraction of the injected |a3|, |a4|.
EFFECT_FRACTION = 0.25


@dataclass(frozen=True)
class SampleBudget:
    """The effective sample count of one (inertia, τ0) point of a noise sweep.

    Attributes
    ----------
    inertia : str
        The inertia entry's label.
    tau0 : float
        Noise correlation time (s).
    slowest_relaxation : float
        Slowest relaxation time of the linearised dynamics (s).
    realisations : int
        Realisations per job.
    span : float
        Sampled time per realisation, ``duration − burn_in`` (s).
    a3, a4 : float
        Standardized skewness and excess kurtosis of the injected noise (dimensionless).
    """

    inertia: str
    tau0: float
    slowest_relaxation: float
    realisations: int
    span: float
    a3: float
    a4: float

    @property
    def correlation_time(self) -> float:
        """``max(τ0, t_slow)`` (s): the time over which one job's samples decorrelate."""
        return max(self.tau0, self.slowest_relaxation)

    @property
    def n_eff(self) -> float:
        """Effective independent samples of one job (dimensionless)."""
        return self.realisations * self.span / self.correlation_time

    @property
    def skewness_stderr(self) -> float:
        """Expected standard error of the skewness, ``sqrt(6/n_eff)`` (near-Gaussian)."""
        return math.sqrt(6.0 / self.n_eff)

    @property
    def kurtosis_stderr(self) -> float:
        """Expected standard error of the excess kurtosis, ``sqrt(24/n_eff)``."""
        return math.sqrt(24.0 / self.n_eff)

    @property
    def enough(self) -> bool:
        """Whether the standard errors are below a quarter of the injected |a3|, |a4|."""
        if self.n_eff < MIN_SAMPLES:
            return False
        return all(
            se <= EFFECT_FRACTION * abs(a)
            for se, a in ((self.skewness_stderr, self.a3), (self.kurtosis_stderr, self.a4))
            if a != 0.0
        )

    def warning(self) -> str:
        """One line: the sample count, the expected errors, what they are against."""
        return (
            f"inertia {self.inertia!r}, tau0 = {self.tau0:g} s: about {self.n_eff:,.0f} "
            f"independent samples per job ({self.realisations} realisations x "
            f"{self.span:g} s / {self.correlation_time:.3g} s, slowest relaxation "
            f"{self.slowest_relaxation:.3g} s): expected standard error of the skewness "
            f"{self.skewness_stderr:.2g} and of the excess kurtosis {self.kurtosis_stderr:.2g} "
            f"against a3 = {self.a3:.3g}, a4 = {self.a4:.3g}; raise simulation.realisations "
            "or simulation.duration"
        )


def sample_budgets(cfg: SweepConfig, ctx: JobContext) -> list[SampleBudget]:
    """One :class:`SampleBudget` per inertia entry and τ0 of a simulated noise sweep.

    Empty for a theory-only or disturbance config. The injected a3, a4 are the noise
    process's at the config's step (at the accuracy step where ``simulation.dt`` is
    omitted; they depend on it for the ``lognormal`` model only).
    """
    from gridnoise.dynamics import accuracy_timestep, slowest_relaxation
    from gridnoise.jobs.noise import NoisePoint, noise_for

    if not cfg.simulate or cfg.noise is None:
        return []
    sim = cfg.simulation
    out = []
    for entry in cfg.inertia:
        system = ctx.system(entry.name)
        t_slow = slowest_relaxation(system)
        for k, tau0 in enumerate(cfg.noise.tau0):
            dt = sim.dt if sim.dt is not None else accuracy_timestep(system, tau0)
            a3, a4 = noise_for(cfg, NoisePoint(tau0, k)).standardized(dt)
            out.append(
                SampleBudget(
                    entry.name,
                    float(tau0),
                    t_slow,
                    int(sim.realisations),
                    float(sim.duration - sim.burn_in),
                    float(a3),
                    float(a4),
                )
            )
    return out
