"""Streaming frequency and line-flow statistics of the ensemble kernels (compiled).

After a sampled step the kernel calls :func:`sample_observables` on the new state
(δ, ω): one pass over the lines forms the flows (and their sums for the frequency of
first-order nodes), one pass over the nodes forms the frequencies. Each observable
keeps, per element and realisation, the centre and the sums Σd..Σd⁴ of the current
batch (as the angles, :func:`~gridnoise.dynamics._kernels.accumulate_sample`) and
the counts of the batch's exceedances and upcrossings. Nothing here runs when only
angles are requested.

Definitions (per sample, after step k, with δP_k the held noise of that step):

- δf_i = θ̇_i / 2π (Hz): ω_i on second-order nodes; on first-order nodes (m = 0)
  θ̇_i = (P_i − Σ_j flow_ij + δP_i,k) / d_i, the right-hand side of their equation of
  motion at the sampled state (the left limit of the held forcing).
- δF_e (pu), oriented from → to as in the case: b cos(Δ⁰)(δ_i − δ_j) in linear runs,
  b sin(Δ⁰ + δ_i − δ_j) − b sin(Δ⁰) in nonlinear runs.
- an exceedance: |δf_i| > the frequency threshold (Hz); |F⁰_e + δF_e| > the line's
  limit (pu: loading threshold × rating; +inf without a rating).
- an upcrossing: δf_i at the previous sample ≤ the threshold < δf_i now.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ._jit import kernel
from ._kernels import HALF_PI, fast_sin

__all__: list[str] = []

TWO_PI_INV = 0.15915494309189535  # 1 / 2π


@kernel
def _sample_flows(d, r0, r1, graph, lines, flow_mom, loading, force, row, first):
    """Scatter the flows of state d into ``force``, add their samples; count bad lines.

    The scatter is :func:`~gridnoise.dynamics._kernels.line_forces` (check, no zeroing):
    the same operations, so a kernel can reuse ``force`` for its next step. Arrays are
    indexed in place, never sliced into rows (here and in :func:`sample_observables`):
    with a row view per line and per node, the observables cost +133 % per step over the
    angles alone on case118 instead of +45 % (``python benchmarks/integrator.py``).
    """
    heads, tails, weight, delta0, linear = graph
    orient, flow0, offset, limit = lines
    moments = flow_mom.shape[1] > 0
    bad = 0
    for e in range(heads.shape[0]):
        i = heads[e]
        j = tails[e]
        b = weight[e]
        d0 = delta0[e]
        if linear:
            for r in range(r0, r1):
                x = d0 + (d[i, r] - d[j, r])
                bad += 0 if abs(x) <= HALF_PI else 1
                v = b * (d[i, r] - d[j, r])
                force[i, r] += v
                force[j, r] -= v
                row[r] = v
        else:
            for r in range(r0, r1):
                x = d0 + (d[i, r] - d[j, r])
                bad += 0 if abs(x) <= HALF_PI else 1
                v = b * fast_sin(x)
                force[i, r] += v
                force[j, r] -= v
                row[r] = v
        if not moments:
            continue
        sg = orient[e]
        f0 = flow0[e]
        off = offset[e]
        lim = limit[e]
        if first:
            for r in range(r0, r1):
                flow_mom[0, e, r] = sg * (row[r] - off)
        for r in range(r0, r1):
            dev = row[r] - off
            loading[e, r] += np.float32(1.0) if abs(f0 + dev) > lim else np.float32(0.0)
            # the sample sg * dev about the centre: its sums of d, d², d³, d⁴
            dd = sg * dev - flow_mom[0, e, r]
            d2 = dd * dd
            flow_mom[1, e, r] += dd
            flow_mom[2, e, r] += d2
            flow_mom[3, e, r] += d2 * dd
            flow_mom[4, e, r] += d2 * d2
    return bad


@nb.njit(cache=True, inline="always")
def _frequency_row(mom, counts, i, row, thr, r0, r1, first):
    """Add the frequencies row[r0:r1] (Hz) of node i: moments, exceedances, upcrossings."""
    exceed, upcross, previous, _loading = counts
    if first:
        for r in range(r0, r1):
            mom[0, i, r] = row[r]
            previous[i, r] = row[r]
    for r in range(r0, r1):
        f = row[r]
        dd = f - mom[0, i, r]
        d2 = dd * dd
        mom[1, i, r] += dd
        mom[2, i, r] += d2
        mom[3, i, r] += d2 * dd
        mom[4, i, r] += d2 * d2
        exceed[i, r] += np.float32(1.0) if abs(f) > thr else np.float32(0.0)
        upcross[i, r] += np.float32(1.0) if previous[i, r] <= thr < f else np.float32(0.0)
        previous[i, r] = f


@kernel
def sample_observables(d, w, noise_k, src, r0, r1, graph, obs, force, first):
    """Add the sample of the state (d, w) to the observables' batch sums.

    Parameters
    ----------
    d, w : ndarray (N, R)
        δ (rad) and ω (rad/s) after the sampled step.
    noise_k : ndarray (M, R)
        The held δP (pu) of that step at the sources ``src``.
    r0, r1 : uint64
        Realisation columns to process.
    graph : tuple
        ``(heads, tails, weight, delta0, linear)`` of the kernel.
    obs : tuple
        ``(flags, nodes, lines, freq_mom, flow_mom, counts, row, weights)``:
        flags (2,) int64 (frequency, flow); nodes ``(p_base, dinv, order2, forced,
        threshold)`` (``forced``: first-order source rows); lines ``(orient, flow0,
        offset, limit)`` (E,) each; freq_mom (5, N, R) / flow_mom (5, E, R) (empty when
        off); counts ``(exceed (N, R), upcross (N, R), previous (N, R), loading (E, R))``;
        row (R,) scratch; weights: the angle reference (unused here).
    force : ndarray (N, R)
        Zero on entry; receives the line sums Σ_e ±flow_e of d (pu), no noise.
    first : bool
        The run's first sample: set the centres, count no upcrossing.

    Returns
    -------
    int
        The number of (line, realisation) pairs with |Δ⁰ + δ_i − δ_j| > π/2 or NaN.
    """
    flags, nodes, lines, freq_mom, flow_mom, counts, row, _weights = obs
    p_base, dinv, order2, forced, threshold = nodes
    bad = _sample_flows(d, r0, r1, graph, lines, flow_mom, counts[3], force, row, first)
    if flags[0] == 0:
        return bad
    thr = threshold[0]
    for i in range(d.shape[0]):
        if order2[i]:
            for r in range(r0, r1):
                row[r] = w[i, r] * TWO_PI_INV
        elif not forced[i]:
            pb = p_base[i]
            di = dinv[i]
            for r in range(r0, r1):
                row[r] = (pb - force[i, r]) * di * TWO_PI_INV
        else:
            continue
        _frequency_row(freq_mom, counts, i, row, thr, r0, r1, first)
    for q in range(src.shape[0]):
        i = src[q]
        if forced[i]:
            pb = p_base[i]
            di = dinv[i]
            for r in range(r0, r1):
                row[r] = (pb - (force[i, r] - noise_k[q, r])) * di * TWO_PI_INV
            _frequency_row(freq_mom, counts, i, row, thr, r0, r1, first)
    return bad


def disabled(n: int, r: int, weights=None) -> tuple:
    """An ``obs`` tuple with every observable off (the types of an enabled one).

    ``weights`` (N,) in kernel order: the angle reference (None: the plain mean).
    """
    e1 = np.zeros(0)
    e3 = np.zeros((5, 0, 0))
    e2 = np.zeros((0, 0))
    f2 = np.zeros((0, 0), np.float32)
    return (
        np.zeros(2, np.int64),
        (e1, e1, np.zeros(0, np.bool_), np.zeros(0, np.bool_), np.zeros(1)),
        (e1, e1, e1, e1),
        e3,
        e3,
        (f2, f2, e2, f2),
        e1,
        e1 if weights is None else np.ascontiguousarray(weights, dtype=np.float64),
    )


#: Observables a simulation can stream besides the angles.
NAMES = ("frequency", "flow")


class ObservableStats:
    """The kernel's ``obs`` buffers and the batch statistics of the observables.

    Parameters
    ----------
    system : SwingSystem
        The job's system (node and line order of the results).
    kernel_system : SwingSystem
        The same system in the kernel's locality order (:func:`permuted`).
    order : ndarray of int
        Kernel row k is system node ``order[k]``.
    observables : collection of str
        Subset of :data:`NAMES`.
    sources : ndarray of int
        Source nodes (system order).
    linear : bool
        Linear dynamics (flows b cos Δ⁰ (δ_i − δ_j)).
    n_real, batch : int
        Realisations; samples per batch.
    frequency_threshold : float
        Hz.
    loading_limit : ndarray (E,), optional
        Loading threshold × rating (pu) per system line, NaN without a rating.
    """

    def __init__(
        self,
        system,
        kernel_system,
        order: np.ndarray,
        observables,
        sources: np.ndarray,
        *,
        linear: bool,
        n_real: int,
        batch: int,
        frequency_threshold: float,
        loading_limit: np.ndarray | None,
    ) -> None:
        from gridnoise.statistics import BatchFractions, BatchStatistics

        self.frequency = "frequency" in observables
        self.flow = "flow" in observables
        n, e, r = system.n_nodes, system.n_edges, n_real
        inv = np.empty_like(order)
        inv[order] = np.arange(len(order))
        ends = inv[system.edges]
        key = np.sort(ends, axis=1)
        rank = np.lexsort((key[:, 1], key[:, 0]))  # kernel line k is system line rank[k]
        self.rank = rank
        self.inv_nodes = inv
        orient = np.where(ends[rank, 0] < ends[rank, 1], 1.0, -1.0)
        ks = kernel_system
        f0 = ks.susceptance * np.sin(ks.edge_delta0)
        limit = np.full(e, np.inf)
        if loading_limit is not None:
            lim = np.asarray(loading_limit, dtype=np.float64)[rank]
            limit = np.where(np.isfinite(lim), lim, np.inf)
        self.has_limit = np.isfinite(limit)[np.argsort(rank)]
        order2 = np.ascontiguousarray(ks.second_order, dtype=np.bool_)
        p_base = np.zeros(n) if linear else np.array(ks.power, dtype=np.float64)
        forced = np.zeros(n, dtype=np.bool_)
        forced[inv[np.asarray(sources)]] = True
        forced &= ~order2
        nodes = (
            p_base,
            1.0 / np.array(ks.damping),
            order2,
            forced,
            np.array([frequency_threshold]),
        )
        lines = (orient, f0, np.zeros(e) if linear else f0.copy(), limit)
        self.freq_mom = np.zeros((5, n, r) if self.frequency else (5, 0, 0))
        self.flow_mom = np.zeros((5, e, r) if self.flow else (5, 0, 0))
        zn = (n, r) if self.frequency else (0, 0)
        ze = (e, r) if self.flow else (0, 0)
        # event counts in float32 (exact to 2**24 per batch): less memory traffic
        self.counts = (
            np.zeros(zn, np.float32),
            np.zeros(zn, np.float32),
            np.zeros(zn),
            np.zeros(ze, np.float32),
        )
        flags = np.array([self.frequency, self.flow], dtype=np.int64)
        self.obs = (
            flags,
            nodes,
            lines,
            self.freq_mom,
            self.flow_mom,
            self.counts,
            np.zeros(r),
            np.zeros(0),
        )
        self.batch = batch
        self._first = True
        self.stats = {}
        if self.frequency:
            self.stats["frequency"] = BatchStatistics((n, r), batch, realisation_axis=1)
            self.stats["frequency_exceedance"] = BatchFractions((n, r), 1)
            self.stats["frequency_upcrossings"] = BatchFractions((n, r), 1)
        if self.flow:
            self.stats["flow"] = BatchStatistics((e, r), batch, realisation_axis=1)
            self.stats["loading_exceedance"] = BatchFractions((e, r), 1)

    def flush(self, count: int) -> None:
        """Hand the kernel's sums and counts of one batch of ``count`` samples on."""
        from gridnoise.statistics import MomentAccumulator

        finished = count == self.batch
        for name, mom in (("frequency", self.freq_mom), ("flow", self.flow_mom)):
            if name in self.stats:
                acc = MomentAccumulator.from_sums(count, *mom)
                self.stats[name].add_batch(acc)
                mom[0] = acc.mean
                mom[1:] = 0.0
        exceed, upcross, _previous, loading = self.counts
        if self.frequency:
            self.stats["frequency_exceedance"].add_batch(exceed, count, finished=finished)
            intervals = count - 1 if self._first else count
            self.stats["frequency_upcrossings"].add_batch(upcross, intervals, finished=finished)
            exceed[...] = 0.0
            upcross[...] = 0.0
        if self.flow:
            self.stats["loading_exceedance"].add_batch(loading, count, finished=finished)
            loading[...] = 0.0
        self._first = False

    def result(self, sample_interval: float) -> dict[str, np.ndarray]:
        """Per-node and per-line results in the system's order.

        ``sample_interval`` (s) turns upcrossings per sample interval into per hour.
        """
        out: dict[str, np.ndarray] = {}
        back = np.argsort(self.rank)
        for name, index in (("frequency", self.inv_nodes), ("flow", back)):
            if name not in self.stats:
                continue
            res = self.stats[name].result()
            for key in ("mean", "variance", "skewness", "kurtosis"):
                out[f"{name}_{key}"] = res[key][index]
                out[f"{name}_{key}_stderr"] = res[f"{key}_stderr"][index]
        per_hour = 3600.0 / sample_interval
        for name, index, scale in (
            ("frequency_exceedance", self.inv_nodes, 1.0),
            ("frequency_upcrossings", self.inv_nodes, per_hour),
            ("loading_exceedance", back, 1.0),
        ):
            if name not in self.stats:
                continue
            value, stderr = self.stats[name].result()
            value, stderr = value[index] * scale, stderr[index] * scale
            if name == "loading_exceedance":
                value = np.where(self.has_limit, value, np.nan)
                stderr = np.where(self.has_limit, stderr, np.nan)
            out[name], out[f"{name}_stderr"] = value, stderr
        return out
