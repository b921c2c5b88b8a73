"""The ensemble driver: R realisations of the swing equations under feed-in noise.

A job integrates in blocks of steps: per block, each source's noise process is
sampled once for all R realisations (its own ``numpy.random.Generator``, spawned from
the job's ``SeedSequence``) and a compiled kernel advances the block. After each
sampled step the kernel forms the deviations x_i = δ_i − mean_j δ_j (δ = θ − θ⁰; the
drifting zero mode drops out) and adds them to per-element sums of (x − c)^p,
p = 1..4, about a per-batch centre c (the previous batch's mean; the first sample for
the first batch), with no extra pass over the state in RK4: the network mean is summed
in the last stage and the sums are updated row by row in the next step's first stage.
Blocks end on batch boundaries, where the sums are shifted exactly to the batch's
central moments (:meth:`gridnoise.statistics.MomentAccumulator.from_sums`) and handed
to :meth:`gridnoise.statistics.BatchStatistics.add_batch`. A sample buffer is written
only for histograms and series, and only at the observation nodes: a 60-bin histogram
at five nodes costs 0.3–1.7 % of RK4's time on pegase2869 and pegase9241
(``python benchmarks/kernel_rates.py --histogram``; 15–17 % when every node's sample
was buffered). Statistics overhead on pegase2869 (R = 64, RK4,
``benchmarks/integrator.py``): 30% with a 32 MB sample buffer and a second pass,
≈ 12% fused. Memory is O(N·R), never O(T·N).

Accuracy (weak order). Over step k the exact step average of δP is held, so each step
is an autonomous problem that RK4 solves to order 4 and ROS34PW2 to order 3
(tests/test_dynamics_integrators.py). The hold itself is second order in the
stationary variance: within a step the forcing's fluctuation about its average has
zero mean, and for the linear dynamics under white noise (τ0 ≪ dt) the discrete
stationary variance is D/(2|μ|) (1 + O(h²)). Measured with common random numbers
(``noise_substeps``), κ2 converges at order ≈ 2.2–2.5: RK4 on pegase2869
``homogeneous`` at dt = 0.01 s is within 0.03% (max over nodes) of dt = 0.0025 s;
ROS34PW2 on pegase2869 ``realistic`` within 0.32% (τ0 = 1 s) and 1.5% (τ0 = 0.1 s).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
from threadpoolctl import threadpool_limits

from gridnoise.noise import CommonFactorNoise
from gridnoise.statistics import BatchStatistics, MomentAccumulator

from . import _blocking, _memory, _observables
from ._errors import SimulationError
from ._result import SimulationResult
from ._rk4 import rk4_block
from ._sampling import Histogram, NoiseStream
from ._stiff import factor_order, factorise, ros34pw2_transformed, ros_block
from ._system import SwingSystem, locality_order, permuted
from ._timestep import (
    Dynamics,
    Scheme,
    check_stable_dt,
    choose_scheme,
    max_stable_dt,
    slowest_relaxation,
    whole_step,
)

logger = logging.getLogger(__name__)

__all__ = ["simulate", "propagate"]

#: Target size (bytes) of the sample buffer for histograms and series, per block.
SAMPLE_BUFFER_BYTES = 32 * 2**20
#: Batches span this many correlation times max(τ0, slowest relaxation time), an upper
#: estimate of the samples' integrated autocorrelation time (BatchStatistics asks for
#: batches of >= 20 of those).
BATCH_CORRELATION_TIMES = 20.0
#: Realisations advanced together in deterministic runs (:func:`propagate`); noise runs
#: pick theirs from the caches (:func:`gridnoise.dynamics._blocking.block_size`).
DEFAULT_CHUNK = 64
#: Steps per block during burn-in.
BURN_BLOCK_STEPS = 256
#: Most steps per block while sampling without a sample buffer.
SAMPLE_BLOCK_STEPS = 256


@dataclass
class _Job:
    """Everything the block loop needs, resolved and validated once."""

    system: SwingSystem
    processes: list
    sources: np.ndarray
    observe: np.ndarray
    dt: float
    scheme: Scheme
    dynamics: Dynamics
    n_steps: int
    burn_steps: int
    sample_every: int
    n_real: int
    seed: np.random.SeedSequence
    chunk: int
    parameters: dict
    threads: int = 1
    noise_substeps: int = 1
    observables: tuple = ()
    frequency_threshold: float = 0.2
    loading_limit: np.ndarray | None = None
    angle_weights: np.ndarray | None = None
    #: :class:`gridnoise.noise.CommonFactorNoise` when the sources share a common factor.
    common: object | None = None


def simulate(
    system: SwingSystem,
    noise,
    sources,
    *,
    dt: float | None = None,
    duration: float,
    burn_in: float = 0.0,
    realisations: int,
    seed,
    dynamics: str = "nonlinear",
    scheme: str = "auto",
    sample_every: int = 1,
    batch_length: int | None = None,
    observe=None,
    histogram_bins: int | None = None,
    histogram_range: tuple | None = None,
    series_every: int | None = None,
    chunk: int | None = None,
    threads: int = 1,
    noise_substeps: int = 1,
    observables: Sequence[str] = (),
    frequency_threshold: float = 0.2,
    loading_limit=None,
    angle_weights=None,
) -> SimulationResult:
    """Simulate R realisations and return per-node stationary statistics.

    Parameters
    ----------
    system : SwingSystem
        Grid, operating point, m and d (`eq:generators`).
    noise : NoiseProcess, sequence of NoiseProcess, or CommonFactorNoise
        Feed-in noise δP: one process for all sources, or one per source, or
        correlated sources δP_s = √ρ C + √(1−ρ) I_s (:class:`gridnoise.noise.
        CommonFactorNoise`; I_s from the streams independent sources use, C from child M).
    sources : array_like of int
        The M distinct source nodes; each gets its own noise stream.
    dt : float, optional
        Step (s); default from :func:`~gridnoise.dynamics.choose_scheme`, shortened to the
        largest step that divides ``duration`` and ``burn_in``
        (:func:`~gridnoise.dynamics.whole_step`); with ``frequency`` or ``flow`` in
        ``observables`` the rule also resolves the local oscillation periods
        (:func:`~gridnoise.dynamics.oscillation_timestep`). A given ``dt`` must divide both.
    duration : float
        Simulated time (s), burn-in included.
    burn_in : float
        Initial time (s) not sampled (the run starts at θ⁰ with stationary noise).
    realisations : int
        R, advanced together.
    seed : numpy.random.SeedSequence, int or sequence of int
        The job's ``SeedSequence`` (an int or a sequence of ints is its entropy); the
        sources' noise streams are its children ``spawn_key + (q,)``, q = 0..M-1.
    dynamics : {"nonlinear", "linear"}
        `eq:generators` or its linearisation `eq:swinglin`.
    scheme : {"auto", "rk4", "ros34pw2"}
        ``auto``: RK4 where the step is within RK4's stability limit, else ROS34PW2.
    sample_every : int
        Steps between samples.
    batch_length : int, optional
        Samples per batch for the standard errors; default spans
        ``BATCH_CORRELATION_TIMES`` (20) × max(τ0, slowest relaxation time), capped at
        the samples per realisation.
    observe : array_like of int, optional
        Observation nodes for histograms and series (default: the sources).
    histogram_bins : int, optional
        Number of histogram bins at the observation nodes. Without ``histogram_range``
        they span ±6 standard deviations of the node, estimated on the first sample
        block after burn-in (its R realisations' first 256 samples, or the first batch's
        if shorter, or fewer where the observation nodes times R exceed 16,384) and
        then fixed.
    histogram_range : (float, float), optional
        Fixed histogram range (rad) for all observation nodes.
    series_every : int, optional
        Keep every ``series_every``-th sample of x at the observation nodes.
    chunk : int, optional
        Realisations advanced together through all the steps of a block (the cache
        block); default at most 64, evened out
        (:func:`gridnoise.dynamics._blocking.block_size`, which says why it is not sized
        from the caches). Results do not depend on it (bit for bit).
    threads : int
        Threads (>= 1; the kernels release the GIL). Each takes a contiguous range of
        whole blocks, in arrays of its own. Results do not depend on it (bit for bit).
        A sweep runs one single-threaded job per core, which is faster for many jobs
        than threads within a job.
    noise_substeps : int
        Sample the noise at ``dt/noise_substeps`` and hold each step's exact average.
        The noise path depends only on (seed, dt/noise_substeps, sources, R), so runs
        at dt and dt/k with ``noise_substeps`` k and 1 share it (common random
        numbers, for step-size studies).
    observables : sequence of {"frequency", "flow"}
        Also stream these (``SimulationResult.observables``): the frequency deviation
        δf_i = θ̇_i/2π (Hz) at every node and the flow deviation δF (pu) on every line
        of ``system``, oriented as its ``edges`` (:mod:`gridnoise.dynamics._observables`
        has the definitions), with moments, exceedance fractions and upcrossing rates.
        Empty (default): angles only, at no extra cost.
    frequency_threshold : float
        |δf| threshold (Hz) of ``frequency_exceedance`` and the level of
        ``frequency_upcrossings`` (> 0).
    loading_limit : array_like (E,), optional
        Per line, the flow (pu) above which |F⁰ + δF| counts for ``loading_exceedance``
        (loading threshold × rating); NaN where the line has no rating.
    angle_weights : array_like (N,), optional
        The angle reference: sample x_i = δ_i − Σ_j w_j δ_j (e.g. the centre of inertia,
        :func:`gridnoise.theory.reference_weights`); default the plain network mean.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        On invalid arguments, or a ``dt`` beyond the scheme's stability limit.
    SimulationError
        When a line's angle difference passes π/2 or turns NaN (the job failed).
    """
    start = time.perf_counter()
    options = dict(
        dt=dt,
        duration=duration,
        burn_in=burn_in,
        realisations=realisations,
        seed=seed,
        dynamics=dynamics,
        scheme=scheme,
        sample_every=sample_every,
        observe=observe,
        chunk=chunk,
        threads=threads,
        noise_substeps=noise_substeps,
        observables=observables,
        frequency_threshold=frequency_threshold,
        loading_limit=loading_limit,
        angle_weights=angle_weights,
    )
    # one BLAS thread for everything (eigsh in the step rule included): same bits
    # whatever the machine's thread count
    with threadpool_limits(limits=1):
        job = _resolve(system, noise, sources, **options)
        n_per_real = (job.n_steps - job.burn_steps) // job.sample_every
        if n_per_real < 2:
            raise ValueError(
                f"only {n_per_real} samples per realisation: increase "
                f"duration or reduce burn_in / sample_every"
            )
        batch = _batch_length(job, batch_length, n_per_real)
        stats, inv, noise_acc, hist, series, extra = _run(
            job, batch, histogram_bins, histogram_range, series_every
        )
        # back from the kernel's locality order to the system's node order
        per_realisation = stats.moments()
        res = {
            key: value[inv] if isinstance(value, np.ndarray) and value.shape == inv.shape else value
            for key, value in stats.result().items()
        }
    noise_pooled = noise_acc.reduce(1)
    kappa = noise_pooled.cumulants()
    a3, a4 = noise_pooled.standardized()
    logger.info(
        "simulated %d steps x %d realisations (%s, dt=%g s) in %.2f s",
        job.n_steps,
        job.n_real,
        job.scheme.value,
        job.dt,
        time.perf_counter() - start,
    )
    return SimulationResult(
        mean=res["mean"],
        variance=res["variance"],
        skewness=res["skewness"],
        kurtosis=res["kurtosis"],
        mean_stderr=res["mean_stderr"],
        variance_stderr=res["variance_stderr"],
        skewness_stderr=res["skewness_stderr"],
        kurtosis_stderr=res["kurtosis_stderr"],
        n_samples=int(res["count"].flat[0]),
        n_batches=res["n_batches"],
        batch_length=batch,
        noise_cumulants={p: kappa[p] for p in (2, 3, 4)},
        noise_standardized=(a3, a4),
        dt=job.dt,
        scheme=job.scheme.value,
        dynamics=job.dynamics.value,
        n_steps=job.n_steps,
        burn_in_steps=job.burn_steps,
        sample_every=job.sample_every,
        sources=job.sources,
        observe=job.observe,
        histogram_edges=None if hist is None else hist[0],
        histogram_counts=None if hist is None else hist[1],
        series=series,
        observables=extra,
        realisation_moments=MomentAccumulator(
            *(getattr(per_realisation, k)[inv] for k in ("count", "mean", "m2", "m3", "m4"))
        ),
        noise_realisation_moments=noise_acc,
        wall_time=time.perf_counter() - start,
    )


def _node_indices(values, n: int, name: str) -> np.ndarray:
    idx = np.atleast_1d(np.asarray(values))
    if idx.ndim != 1 or idx.size == 0 or idx.dtype.kind not in "iu":
        raise ValueError(f"{name} must be a non-empty sequence of node indices")
    idx = idx.astype(np.int64)
    if idx.min() < 0 or idx.max() >= n:
        raise ValueError(f"{name} must lie in 0..{n - 1}, got {idx.min()}..{idx.max()}")
    if len(np.unique(idx)) != len(idx):
        raise ValueError(f"{name} must be distinct nodes")
    return np.ascontiguousarray(idx)


def _count(value: float, dt: float, name: str) -> int:
    steps = value / dt
    k = int(round(steps))
    if abs(steps - k) > 1e-6 * max(1.0, steps):
        raise ValueError(f"{name} = {value} s is not a whole number of steps of dt = {dt} s")
    return k


def _resolve(
    system,
    noise,
    sources,
    *,
    dt,
    duration,
    burn_in,
    realisations,
    seed,
    dynamics,
    scheme,
    sample_every,
    observe,
    chunk,
    noise_substeps,
    threads=1,
    observables=(),
    frequency_threshold=0.2,
    loading_limit=None,
    angle_weights=None,
) -> _Job:
    if not isinstance(system, SwingSystem):
        raise TypeError("system must be a SwingSystem")
    n = system.n_nodes
    sources = _node_indices(sources, n, "sources")
    common = noise if isinstance(noise, CommonFactorNoise) else None
    if common is not None:
        noise = common.component
    processes = list(noise) if isinstance(noise, list | tuple) else [noise] * len(sources)
    if len(processes) != len(sources):
        raise ValueError(f"{len(processes)} noise processes for {len(sources)} sources")
    dynamics = Dynamics.parse(dynamics)
    seed = _seed_sequence(seed)
    tau0 = min(float(p.tau0) for p in processes)
    ruled = dt is None
    scheme, dt = choose_scheme(system, dt, scheme, tau0=tau0, observables=observables)
    dt = float(dt)
    if ruled and math.isfinite(dt) and dt > 0.0:  # the rule's step: whole steps of both spans
        dt = whole_step(dt, duration, burn_in)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    check_stable_dt(system, scheme, dt)
    if int(realisations) != realisations or realisations < 1:
        raise ValueError(f"realisations must be an integer >= 1, got {realisations!r}")
    if int(sample_every) != sample_every or sample_every < 1:
        raise ValueError(f"sample_every must be an integer >= 1, got {sample_every!r}")
    if chunk is not None and (int(chunk) != chunk or chunk < 1):
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    if int(threads) != threads or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    if int(noise_substeps) != noise_substeps or noise_substeps < 1:
        raise ValueError(f"noise_substeps must be an integer >= 1, got {noise_substeps!r}")
    if not (duration > 0.0 and 0.0 <= burn_in < duration):
        raise ValueError(
            f"need duration > burn_in >= 0, got duration={duration!r}, burn_in={burn_in!r}"
        )
    observe = sources if observe is None else _node_indices(observe, n, "observe")
    observables = tuple(dict.fromkeys(observables))
    unknown = sorted(set(observables) - set(_observables.NAMES))
    if unknown:
        raise ValueError(f"observables must be among {list(_observables.NAMES)}, got {unknown}")
    if not (math.isfinite(frequency_threshold) and frequency_threshold > 0.0):
        raise ValueError(f"frequency_threshold must be finite and > 0, got {frequency_threshold!r}")
    if loading_limit is not None:
        loading_limit = np.asarray(loading_limit, dtype=np.float64)
        if loading_limit.shape != (system.n_edges,):
            raise ValueError(
                f"loading_limit must have shape ({system.n_edges},), got {loading_limit.shape}"
            )
    if angle_weights is not None:
        angle_weights = np.asarray(angle_weights, dtype=np.float64)
        if angle_weights.shape != (n,) or not np.all(np.isfinite(angle_weights)):
            raise ValueError(f"angle_weights must be {n} finite weights")
        if abs(angle_weights.sum() - 1.0) > 1e-9:
            raise ValueError(f"angle_weights must sum to 1, got {angle_weights.sum()!r}")
    params = {
        "scheme": scheme.value,
        "dynamics": dynamics.value,
        "dt": dt,
        "seed": _seed_words(seed),
        "sources": sources.tolist(),
        "realisations": int(realisations),
        "duration": duration,
        "burn_in": burn_in,
        "n_nodes": n,
    }
    return _Job(
        system=system,
        processes=processes,
        sources=sources,
        observe=observe,
        dt=dt,
        scheme=scheme,
        dynamics=dynamics,
        n_steps=_count(duration, dt, "duration"),
        burn_steps=_count(burn_in, dt, "burn_in"),
        sample_every=int(sample_every),
        n_real=int(realisations),
        seed=seed,
        chunk=_chunk(chunk, int(realisations), int(threads)),
        parameters=params,
        threads=int(threads),
        noise_substeps=int(noise_substeps),
        observables=observables,
        frequency_threshold=float(frequency_threshold),
        loading_limit=loading_limit,
        angle_weights=angle_weights,
        common=common,
    )


def _chunk(chunk, n_real: int, threads: int) -> int:
    """The block size: ``chunk`` if given, else :func:`~gridnoise.dynamics._blocking.block_size`."""
    return int(chunk) if chunk is not None else _blocking.block_size(n_real, threads)


def _seed_sequence(seed) -> np.random.SeedSequence:
    """The job's ``SeedSequence``: ``seed`` itself, or the sequence of its entropy."""
    if isinstance(seed, np.random.SeedSequence):
        return seed
    try:
        return np.random.SeedSequence(seed)
    except (TypeError, ValueError):
        raise ValueError(
            f"seed must be a numpy.random.SeedSequence or non-negative integer(s), got {seed!r}"
        ) from None


def _seed_words(seed: np.random.SeedSequence):
    """The seed as the job's parameters show it: its entropy (and spawn key, if any)."""
    if not seed.spawn_key:
        return seed.entropy
    return {"entropy": seed.entropy, "spawn_key": list(seed.spawn_key)}


def _batch_length(job: _Job, batch_length: int | None, n_per_real: int) -> int:
    if batch_length is not None:
        if int(batch_length) != batch_length or not 2 <= batch_length <= n_per_real:
            raise ValueError(
                f"batch_length must be an integer in 2..{n_per_real} "
                f"(samples per realisation), got {batch_length!r}"
            )
        return int(batch_length)
    tau = max(max(float(p.tau0) for p in job.processes), slowest_relaxation(job.system))
    want = math.ceil(BATCH_CORRELATION_TIMES * tau / (job.dt * job.sample_every))
    return int(min(max(want, 2), n_per_real))


def _observable_stats(job: _Job, sysm: SwingSystem, order: np.ndarray, n_real: int, batch: int):
    """The frequency and flow statistics of ``n_real`` columns (``sysm``: in kernel order)."""
    return _observables.ObservableStats(
        job.system,
        sysm,
        order,
        job.observables,
        job.sources,
        linear=job.dynamics is Dynamics.LINEAR,
        n_real=n_real,
        batch=batch,
        frequency_threshold=job.frequency_threshold,
        loading_limit=job.loading_limit,
    )


class _Kernel:
    """State, buffers and the compiled block kernel of one scheme.

    The kernel works in a node order of its own: its row k is the system's node
    ``order[k]``; ``inv`` maps a node to its row. RK4's is :func:`locality_order`;
    ROS34PW2's is the pivot order of its sparse LU (:func:`factor_order` of the system in
    locality order), so the solves run in place on the kernel's rows, without the two
    permutation passes per solve that the factor's own order needed (for line forces,
    that order holds the rows of a line less close: mean |i − j| 103 → 760 on
    pegase2869). Every column's operations are fixed by the order; results differ from
    another order's only by the rounding of sums taken in another order.
    """

    def __init__(self, job: _Job, n_slots: int, batch: int = 1) -> None:
        self.order = locality_order(job.system)
        rk4 = job.scheme is Scheme.RK4
        if not rk4:  # rows in the pivot order: the solves need no permutation
            self.order = self.order[factor_order(permuted(job.system, self.order), job.dt)]
        self.inv = np.empty_like(self.order)
        self.inv[self.order] = np.arange(len(self.order))
        sysm = permuted(job.system, self.order)
        n, r = sysm.n_nodes, job.n_real
        self.job = job
        self.system = sysm  # in kernel order
        # the observation nodes' rows: all that histograms and series read
        self.rows = np.ascontiguousarray(self.inv[job.observe], dtype=np.int64)
        # every array the kernel sweeps, in one block, each on a cache line (_memory):
        # state, sample buffer, batch sums, the angle reference, the scheme's buffers
        plane = (n, r)
        stages = [plane] * 5 if rk4 else [plane, plane, (4, n, r), (4, n, r), plane]
        arrays = _memory.zeros(
            [plane, plane, (n_slots, len(self.rows), r), (5, n, r), (r,)] + stages
        )
        self.d, self.w, self.buf, self.moments, mbar = arrays[:5]
        work = tuple(arrays[5:])
        linear = job.dynamics is Dynamics.LINEAR
        self.observed = None
        weights = None if job.angle_weights is None else job.angle_weights[self.order]
        self.obs = _observables.disabled(n, r, weights)
        if job.observables:
            self.observed = _observable_stats(job, sysm, self.order, r, batch)
            self.obs = self.observed.obs[:7] + self.obs[7:]
        weight = sysm.edge_weight if linear else sysm.susceptance
        self.graph = (
            np.ascontiguousarray(sysm.edges[:, 0]),
            np.ascontiguousarray(sysm.edges[:, 1]),
            np.ascontiguousarray(weight, dtype=np.float64),
            np.ascontiguousarray(sysm.edge_delta0, dtype=np.float64),
            linear,
        )
        p_base = np.zeros(n) if linear else np.array(sysm.power, dtype=np.float64)
        order2 = np.ascontiguousarray(sysm.second_order, dtype=np.bool_)
        m, dmp = np.array(sysm.inertia), np.array(sysm.damping)
        self.work = work + (mbar,)  # RK4: ds, ws, acc_d, acc_w, force; ROS34PW2: _stiff's
        if rk4:
            minv = np.where(order2, 1.0 / np.where(order2, m, 1.0), 0.0)
            self.nodes = (p_base, dmp, minv, 1.0 / dmp, order2)
            self.extra = ()
        else:
            # the weights negated: later stages subtract the flows from their rhs
            self.nodes = (p_base, dmp, m, order2, -self.graph[2])
            factor = factorise(sysm, job.dt, natural=True)
            a, c, _, gamma = ros34pw2_transformed()  # m: the last row of a (_finish)
            self.extra = ((a, c, gamma), factor.solve_arrays())

    def advance(
        self, n_steps: int, step0: int, src: np.ndarray, noise: np.ndarray, slot0: int, record: bool
    ) -> int:
        job = self.job
        src = self.inv[src]
        burn = job.burn_steps if record else np.iinfo(np.int64).max // 2
        store = np.int64(1 if self.buf.shape[0] > 0 else 0)
        sampling = (np.int64(burn), np.int64(job.sample_every), np.int64(slot0), store, self.rows)
        fn = rk4_block if job.scheme is Scheme.RK4 else ros_block
        return fn(
            self.d,
            self.w,
            job.dt,
            n_steps,
            step0,
            self.graph,
            self.nodes,
            src,
            noise,
            sampling,
            self.buf,
            self.moments,
            (np.int64(job.chunk), np.int64(0), np.int64(job.n_real)),
            self.work,
            *self.extra,
            self.obs,
        )

    def flush(self, count: int, stats: BatchStatistics) -> None:
        """Hand the sums of a batch of ``count`` samples to ``stats`` (and the observables')."""
        _flush_batch(self.moments, count, stats)
        if self.observed is not None:
            self.observed.flush(count)

    def samples(self, count: int) -> np.ndarray:
        """The first ``count`` samples of the last :meth:`advance` at the observation nodes.

        Shape (count, len(job.observe), R), the nodes in ``job.observe``'s order.
        """
        return self.buf[:count]


class _ThreadedKernel:
    """``simulate(threads=T)``: one :class:`_Kernel` per thread, on disjoint realisations.

    Each thread's kernel has arrays of its own (its columns contiguous), so the threads
    share no memory they write. Threads that wrote disjoint columns of the same rows ran
    at 0.22–1.24x one thread on an AMD EPYC, from run to run (pegase2869, R = 64; a row's
    columns are neighbouring cache lines); separate arrays ran at 1.49–1.75x, and 1.73–1.88x
    once the kernels' loops vectorised rows of 32 (:mod:`gridnoise.dynamics._jit`;
    ``python benchmarks/integrator.py --only threads``). A batch's
    sums are gathered into (…, R) arrays for the statistics and the restarted sums
    scattered back; every column sees the operations of one thread, so the bits do not
    change.
    """

    def __init__(self, job: _Job, n_slots: int, batch: int, ranges) -> None:
        self.ranges = ranges
        self.parts = [
            _Kernel(replace(job, n_real=hi - lo, threads=1), n_slots, batch) for lo, hi in ranges
        ]
        self.inv = self.parts[0].inv
        # one pool for all blocks (its threads end with it: ThreadPoolExecutor's own
        # weak reference wakes them when the kernel is dropped)
        self._pool = ThreadPoolExecutor(max_workers=len(self.parts))
        r = job.n_real
        first = self.parts[0]
        self.moments = np.zeros(first.moments.shape[:-1] + (r,))
        self.observed = None
        if first.observed is not None:
            # the statistics of all R columns, fed from the parts' sums at every flush
            self.observed = _observable_stats(job, first.system, first.order, r, batch)

    def _pairs(self):
        """(gathered, [the parts' arrays]) for every (…, R) array a flush changes."""
        yield self.moments, [p.moments for p in self.parts]
        if self.observed is not None:
            parts = [p.observed for p in self.parts]
            yield self.observed.freq_mom, [o.freq_mom for o in parts]
            yield self.observed.flow_mom, [o.flow_mom for o in parts]
            for k in (0, 1, 3):  # exceedances, upcrossings, loading (not the last sample)
                yield self.observed.counts[k], [o.counts[k] for o in parts]

    def advance(
        self, n_steps: int, step0: int, src: np.ndarray, noise: np.ndarray, slot0: int, record: bool
    ) -> int:
        def part(k: int) -> int:
            lo, hi = self.ranges[k]
            block = np.ascontiguousarray(noise[..., lo:hi])
            return self.parts[k].advance(n_steps, step0, src, block, slot0, record)

        # the kernels release the GIL
        failed = list(self._pool.map(part, range(len(self.parts))))
        # the first failing range in column order: what one thread would have returned
        return next((f for f in failed if f >= 0), -1)

    def flush(self, count: int, stats: BatchStatistics) -> None:
        pairs = list(self._pairs())
        for whole, parts in pairs:
            if whole.size:
                np.concatenate(parts, axis=-1, out=whole)
        _flush_batch(self.moments, count, stats)
        if self.observed is not None:
            self.observed.flush(count)
        for whole, parts in pairs:
            for (lo, hi), a in zip(self.ranges, parts, strict=True):
                a[...] = whole[..., lo:hi]

    def samples(self, count: int) -> np.ndarray:
        return np.concatenate([p.buf[:count] for p in self.parts], axis=-1)


def _kernel(job: _Job, n_slots: int, batch: int):
    """The job's kernel: a :class:`_ThreadedKernel` where its threads get columns."""
    ranges = _blocking.column_ranges(job.n_real, job.chunk, job.threads)
    if len(ranges) == 1:
        return _Kernel(job, n_slots, batch)
    return _ThreadedKernel(job, n_slots, batch, ranges)


def _run(job: _Job, batch: int, histogram_bins, histogram_range, series_every):
    n, r, m = job.system.n_nodes, job.n_real, len(job.sources)
    store = bool(histogram_bins or series_every)
    n_obs = len(job.observe)
    n_slots = int(np.clip(SAMPLE_BUFFER_BYTES // (8 * n_obs * r), 4, 256)) if store else 0
    kernel = _kernel(job, n_slots, batch)
    noise_stream = NoiseStream(
        job.processes, job.seed, r, job.dt, job.noise_substeps, common=job.common
    )
    stats = BatchStatistics((n, r), batch, realisation_axis=1)
    noise_acc = MomentAccumulator.empty((m, r))
    # the samples' rows are the observation nodes, in order
    hist = Histogram(np.arange(n_obs), histogram_bins, histogram_range) if histogram_bins else None
    series = [] if series_every else None
    max_sampling = n_slots * job.sample_every if store else SAMPLE_BLOCK_STEPS
    batch_steps = batch * job.sample_every
    flushed = 0  # samples handed to stats
    step = 0
    while step < job.n_steps:
        burning = step < job.burn_steps
        if burning:
            size = min(BURN_BLOCK_STEPS, job.burn_steps - step)
        else:
            # end blocks on batch boundaries (after the batch's last sampled step)
            to_batch_end = batch_steps - (step - job.burn_steps) % batch_steps
            size = min(max_sampling, to_batch_end, job.n_steps - step)
        noise = noise_stream.take(size)
        slot0 = 0 if burning else (step - job.burn_steps) // job.sample_every
        failed = kernel.advance(size, step, job.sources, noise, slot0, not burning)
        if failed >= 0:
            raise _failure(job, failed)
        if not burning:
            noise_acc.update(noise, axis=0)
            done = (step + size - job.burn_steps) // job.sample_every
            pending = done - flushed
            if pending == batch or (step + size >= job.n_steps and pending > 0):
                kernel.flush(pending, stats)
                flushed = done
            if store:
                block = kernel.samples(done - slot0)
                if hist is not None:
                    hist.update(block)
                if series is not None:
                    first = (-slot0) % series_every
                    series.append(block[first::series_every].copy())
        step += size
    out_hist = None if hist is None else hist.result()
    out_series = None if series is None else np.concatenate(series, axis=0)
    extra = {} if kernel.observed is None else kernel.observed.result(job.dt * job.sample_every)
    return stats, kernel.inv, noise_acc, out_hist, out_series, extra


def _flush_batch(moments: np.ndarray, count: int, stats: BatchStatistics) -> None:
    """Hand the kernel's sums of one batch to ``stats``; restart them about its mean."""
    acc = MomentAccumulator.from_sums(count, *moments)
    stats.add_batch(acc)
    moments[0] = acc.mean
    moments[1:] = 0.0


#: A step within this fraction of the stability limit is not suspected of a divergence.
_SAFE_FRACTION = 0.5


def _failure(job: _Job, steps_done: int) -> SimulationError:
    t = steps_done * job.dt
    limit = max_stable_dt(job.system, job.scheme)
    if job.dt > _SAFE_FRACTION * limit:
        safe = _SAFE_FRACTION * limit
        advice = (
            f"dt = {job.dt:.3g} s is close to the {job.scheme.value} stability limit "
            f"{limit:.3g} s: a safe dt for a rerun is {safe:.3g} s"
        )
    else:
        safe = job.dt
        bound = f"limit ({limit:.3g} s)" if math.isfinite(limit) else "limit (none: L-stable)"
        advice = (
            f"dt = {job.dt:.3g} s is well inside the {job.scheme.value} stability {bound}, "
            "so the noise itself drives the grid out of synchrony (a smaller noise sigma "
            "or more damping keeps it synchronous)"
        )
    msg = (
        f"loss of synchrony (a line's |θ_i − θ_j| passed π/2, or NaN) after {steps_done} "
        f"steps, t = {t:.6g} s, with {job.parameters}; {advice}"
    )
    return SimulationError(
        msg, reason="synchrony", time=t, dt=job.dt, safe_dt=safe, parameters=job.parameters
    )


def propagate(
    system: SwingSystem,
    delta: np.ndarray,
    omega: np.ndarray | None = None,
    *,
    dt: float,
    n_steps: int,
    sources=None,
    forcing: np.ndarray | None = None,
    dynamics: str = "nonlinear",
    scheme: str = "rk4",
) -> tuple[np.ndarray, np.ndarray]:
    """Advance given states deterministically (no noise, no statistics).

    Parameters
    ----------
    system : SwingSystem
    delta : ndarray (N, R)
        Initial δ = θ − θ⁰ (rad) for R states.
    omega : ndarray (N, R), optional
        Initial ω = θ̇ (rad/s; rows of first-order nodes ignored); default zero.
    dt : float
        Step (s).
    n_steps : int
        Steps to take.
    sources : array_like of int, optional
        Nodes that receive ``forcing``.
    forcing : ndarray (n_steps, M, R), optional
        δP (pu) held over each step at the sources.
    dynamics : {"nonlinear", "linear"}
    scheme : {"rk4", "ros34pw2"}

    Returns
    -------
    delta, omega : ndarray (N, R)
        States after ``n_steps`` steps.

    Raises
    ------
    SimulationError
        On loss of synchrony.
    """
    n = system.n_nodes
    d0 = np.array(delta, dtype=np.float64, ndmin=2, order="C", copy=True)
    if d0.shape[0] != n:
        raise ValueError(f"delta must have shape (N={n}, R), got {d0.shape}")
    r = d0.shape[1]
    src = np.zeros(0, dtype=np.int64) if sources is None else _node_indices(sources, n, "sources")
    noise = (
        np.zeros((n_steps, len(src), r))
        if forcing is None
        else np.ascontiguousarray(forcing, dtype=np.float64)
    )
    if noise.shape != (n_steps, len(src), r):
        raise ValueError(f"forcing must have shape {(n_steps, len(src), r)}, got {noise.shape}")
    sch = Scheme.parse(scheme)
    if sch is Scheme.AUTO:
        raise ValueError("propagate needs scheme='rk4' or 'ros34pw2'")
    job = deterministic_job(system, src, dt, n_steps, sch, dynamics, r)
    kernel = _Kernel(job, 1)
    kernel.d[...] = d0[kernel.order]
    if omega is not None:
        kernel.w[...] = np.where(system.second_order[:, None], omega, 0.0)[kernel.order]
    with threadpool_limits(limits=1):
        failed = kernel.advance(int(n_steps), 0, src, noise, 0, False)
    if failed >= 0:
        raise _failure(job, failed)
    return kernel.d[kernel.inv], kernel.w[kernel.inv]


def deterministic_job(system, src, dt, n_steps, scheme: Scheme, dynamics, n_real: int) -> _Job:
    """The job of a deterministic run of ``n_real`` given states (no noise, no samples)."""
    return _Job(
        system=system,
        processes=[],
        sources=src,
        observe=src,
        dt=float(dt),
        scheme=scheme,
        dynamics=Dynamics.parse(dynamics),
        n_steps=int(n_steps),
        burn_steps=int(n_steps),
        sample_every=1,
        n_real=n_real,
        seed=np.random.SeedSequence(0),
        chunk=DEFAULT_CHUNK,
        parameters={"scheme": scheme.value, "dt": dt},
    )
