"""Per-block helpers of the driver: the noise stream and the observation histograms."""

from __future__ import annotations

import numpy as np

__all__: list[str] = []

#: Size (bytes) of one chunk of fine noise steps drawn at once.
NOISE_CHUNK_BYTES = 4 * 2**20
#: Histogram half-width in units of the node's standard deviation.
HISTOGRAM_HALF_WIDTH = 6.0


class NoiseStream:
    """Held noise per step, drawn in fixed chunks of fine steps of dt/substeps.

    Each source's process is sampled ``chunk`` fine steps at a time, whatever the
    integrator's block sizes, so the noise path depends only on (seed, dt/substeps,
    M, R): runs at dt and at dt/k with ``substeps`` k and 1 see the same δP path
    (common random numbers). A step's held value is the mean of its substeps' step
    averages, i.e. exactly the average of δP over the step.

    With ``common`` (a :class:`gridnoise.noise.CommonFactorNoise`) the processes are the
    independent parts I_s, drawn from the same children as independent sources, and one
    more stream (child M) carries the common factor C; the held values are
    ``common.mix(I, C)``.
    """

    def __init__(
        self,
        processes,
        seed: np.random.SeedSequence,
        n_real: int,
        dt: float,
        substeps: int,
        common=None,
    ) -> None:
        m = len(processes)
        self.common = common
        if common is not None:
            processes = [*processes, common.component]
        self.processes = processes
        self.fine_dt = dt / substeps
        self.substeps = substeps
        children = _children(seed, len(processes))
        self.rngs = [np.random.Generator(np.random.PCG64(c)) for c in children]
        self.states = [
            p.initial_state(n_real, g) for p, g in zip(processes, self.rngs, strict=True)
        ]
        self.chunk = int(np.clip(NOISE_CHUNK_BYTES // (8 * m * n_real), 16, 4096))
        self.buffer = np.empty((0, m, n_real))
        self._drawn = len(processes)  # streams drawn per chunk (M, or M + 1 with C)

    def take(self, n_steps: int) -> np.ndarray:
        """Held δP (pu) of the next ``n_steps`` steps, shape (n_steps, M, R)."""
        need = n_steps * self.substeps
        parts = [self.buffer]
        have = len(self.buffer)
        while have < need:
            fresh = np.empty((self.chunk, self._drawn, self.buffer.shape[2]))
            for q, (proc, g) in enumerate(zip(self.processes, self.rngs, strict=True)):
                avg, _end, self.states[q] = proc.sample_block(
                    self.states[q], self.chunk, self.fine_dt, g
                )
                fresh[:, q, :] = avg
            if self.common is not None:
                fresh = self.common.mix(fresh[:, :-1, :], fresh[:, -1, :])
            parts.append(fresh)
            have += self.chunk
        fine = np.concatenate(parts, axis=0)
        self.buffer = fine[need:]
        fine = fine[:need]
        if self.substeps == 1:
            return np.ascontiguousarray(fine)
        return fine.reshape(n_steps, self.substeps, *fine.shape[1:]).mean(axis=1)


def _children(seed: np.random.SeedSequence, m: int) -> list[np.random.SeedSequence]:
    """``seed.spawn(m)`` of a fresh ``seed``, without counting the children on ``seed``.

    The same children however often a job's seed is used (``spawn`` would number them
    on from the last call).
    """
    return [
        np.random.SeedSequence(
            seed.entropy, spawn_key=(*seed.spawn_key, q), pool_size=seed.pool_size
        )
        for q in range(m)
    ]


class Histogram:
    """Fixed-bin histograms of x at the observation nodes, pooled over realisations."""

    def __init__(self, observe: np.ndarray, bins: int, value_range) -> None:
        if int(bins) != bins or bins < 1:
            raise ValueError(f"histogram_bins must be an integer >= 1, got {bins!r}")
        self.observe = observe
        self.bins = int(bins)
        self.edges = None
        if value_range is not None:
            lo, hi = (float(v) for v in value_range)
            if not lo < hi:
                raise ValueError(f"histogram_range must be (low, high), got {value_range!r}")
            self.edges = np.tile(np.linspace(lo, hi, self.bins + 1), (len(observe), 1))
        self.counts = np.zeros((len(observe), self.bins + 2), dtype=np.int64)

    def update(self, block: np.ndarray) -> None:
        x = block[:, self.observe, :]
        if self.edges is None:
            std = np.sqrt(np.mean((x - x.mean(axis=(0, 2), keepdims=True)) ** 2, axis=(0, 2)))
            std = np.where(std > 0.0, std, 1.0)
            grid = np.linspace(-HISTOGRAM_HALF_WIDTH, HISTOGRAM_HALF_WIDTH, self.bins + 1)
            self.edges = std[:, None] * grid[None, :]
        for q in range(len(self.observe)):
            idx = np.searchsorted(self.edges[q], x[:, q, :].ravel(), side="right")
            self.counts[q] += np.bincount(idx, minlength=self.bins + 2)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        return self.edges, self.counts
