"""The result of an ensemble job."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gridnoise.statistics import MomentAccumulator

__all__ = ["SimulationResult"]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Stationary statistics of the angle deviations of one ensemble job.

    Attributes
    ----------
    mean, variance, skewness, kurtosis : ndarray (N,)
        Per node, of x_i = δ_i − mean_j δ_j pooled over time and realisations: mean
        (rad), variance κ2 (rad²), skewness κ3/κ2^1.5, excess kurtosis κ4/κ2².
    mean_stderr, variance_stderr, skewness_stderr, kurtosis_stderr : ndarray (N,)
        Standard errors from batch means (NaN with fewer than 2 batches).
    n_samples : int
        Samples per node pooled over realisations.
    n_batches : int
        Finished (batch, realisation) estimates behind the standard errors.
    batch_length : int
        Samples per batch.
    noise_cumulants : dict of int to ndarray (M,)
        Measured κ2, κ3, κ4 (pu^p) of the held step averages of δP at each source.
    noise_standardized : tuple of ndarray (M,)
        Their a3 = κ3/κ2^1.5 and a4 = κ4/κ2².
    realisation_moments : MomentAccumulator or None
        Per node and realisation (N, R), the moments of the sampled x_i (rad), for
        estimates that pair nodes with the noise realisation (a jackknife over
        realisations, :func:`gridnoise.statistics.common_mode_corrected`).
    noise_realisation_moments : MomentAccumulator or None
        Per source and realisation (M, R), the moments of the held δP values (pu).
    dt : float
        Step used (s).
    scheme, dynamics : str
        Scheme (``rk4`` or ``ros34pw2``) and dynamics used.
    n_steps, burn_in_steps, sample_every : int
        Steps simulated, of which burn-in, and steps between samples.
    sources, observe : ndarray of int
        Source nodes and observation nodes.
    histogram_edges, histogram_counts : ndarray or None
        (K, B+1) edges (rad) and (K, B+2) counts per observation node (first and last
        columns: below and above the range), pooled over realisations.
    series : ndarray or None
        (S, K, R) subsampled x at the observation nodes (rad), every
        ``series_every``-th sample.
    observables : dict of str to ndarray
        With ``simulate(observables=...)``: per node (N,) ``frequency_mean`` (Hz),
        ``frequency_variance`` (Hz²), ``frequency_skewness``, ``frequency_kurtosis``,
        ``frequency_exceedance`` (fraction of samples with |δf| > the threshold),
        ``frequency_upcrossings`` (upcrossings of +threshold per hour); per line (E,)
        ``flow_mean`` (pu), ``flow_variance`` (pu²), ``flow_skewness``,
        ``flow_kurtosis``, ``loading_exceedance`` (NaN without a loading limit); each
        with its ``*_stderr`` (batch means). Empty otherwise.
    status : str
        ``"ok"`` (failed jobs raise :class:`SimulationError`).
    wall_time : float
        Seconds spent (informational: not part of the reproducible result).
    """

    mean: np.ndarray
    variance: np.ndarray
    skewness: np.ndarray
    kurtosis: np.ndarray
    mean_stderr: np.ndarray
    variance_stderr: np.ndarray
    skewness_stderr: np.ndarray
    kurtosis_stderr: np.ndarray
    n_samples: int
    n_batches: int
    batch_length: int
    noise_cumulants: dict[int, np.ndarray]
    noise_standardized: tuple[np.ndarray, np.ndarray]
    dt: float
    scheme: str
    dynamics: str
    n_steps: int
    burn_in_steps: int
    sample_every: int
    sources: np.ndarray
    observe: np.ndarray
    histogram_edges: np.ndarray | None = None
    histogram_counts: np.ndarray | None = None
    series: np.ndarray | None = None
    observables: dict[str, np.ndarray] = field(default_factory=dict)
    realisation_moments: MomentAccumulator | None = None
    noise_realisation_moments: MomentAccumulator | None = None
    status: str = "ok"
    wall_time: float = field(default=0.0, compare=False)
