"""Pooled cumulants with standard errors from batch means of the linearised statistics."""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np

from ._moments import MomentAccumulator, _safe_divide

logger = logging.getLogger(__name__)

__all__ = ["BatchStatistics"]

_NAMES = ("mean", "variance", "skewness", "kurtosis")


def _power_means(batches: MomentAccumulator, reference: np.ndarray) -> np.ndarray:
    """Batch averages z_p = ⟨(x − c)^p⟩, p = 1..4, from batch central moments; (4, nb, *shape)."""
    n = batches.count
    delta = batches.mean - reference
    m2, m3, m4 = (_safe_divide(getattr(batches, f"m{p}"), n) for p in (2, 3, 4))
    d2 = delta * delta  # products, not **: numpy's pow is ~100× slower here
    return np.stack(
        [
            delta,
            m2 + d2,
            m3 + (3 * m2 + d2) * delta,
            m4 + (4 * m3 + (6 * m2 + d2) * delta) * delta,
        ]
    )


def _shift_matrix(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A, a with ⟨(x − c − e)^p⟩ = Σ_q A[p, q] ⟨(x − c)^q⟩ + a[p] (binomial), p, q = 1..4."""
    a_mat = np.zeros((4, 4, *e.shape))
    for p in range(1, 5):
        for q in range(1, p + 1):
            a_mat[p - 1, q - 1] = math.comb(p, q) * (-e) ** (p - q)
    offset = np.stack([(-e) ** p for p in range(1, 5)])
    return a_mat, offset


class _PowerMoments:
    """Count, mean vector and co-moment matrix of the vectors z_b over batch units b."""

    def __init__(self, count: np.ndarray, mean: np.ndarray, comoment: np.ndarray) -> None:
        self.count, self.mean, self.comoment = count, mean, comoment

    @classmethod
    def empty(cls, shape: tuple[int, ...]) -> _PowerMoments:
        return cls(np.zeros(shape), np.zeros((4, *shape)), np.zeros((4, 4, *shape)))

    @classmethod
    def from_units(cls, z: np.ndarray) -> _PowerMoments:
        """Moments over axis 1 of z, shape (4, nb, *shape)."""
        mean = z.mean(axis=1)
        d = z - mean[:, None]
        return cls(
            np.full(mean.shape[1:], float(z.shape[1])), mean, np.einsum("pb...,qb...->pq...", d, d)
        )

    def merge(self, other: _PowerMoments) -> _PowerMoments:
        """Chan et al.'s pairwise update of a mean vector and co-moment matrix."""
        n = self.count + other.count
        weight = _safe_divide(other.count, n)
        weight = np.where(n > 0, weight, 0.0)
        delta = other.mean - self.mean
        mean = self.mean + delta * weight
        cross = np.einsum("p...,q...->pq...", delta, delta) * (self.count * weight)
        return _PowerMoments(n, mean, self.comoment + other.comoment + cross)

    def shifted(self, e: np.ndarray) -> _PowerMoments:
        """The same units with z about the reference c + e instead of c (exact)."""
        a_mat, offset = _shift_matrix(e)
        mean = np.einsum("pq...,q...->p...", a_mat, self.mean) + offset
        comoment = np.einsum("pr...,rs...,qs...->pq...", a_mat, self.comoment, a_mat)
        return _PowerMoments(self.count, mean, comoment)

    def reduce(self, axis: int) -> _PowerMoments:
        """Pool the units of all elements along ``axis`` of the element shape."""
        out = _PowerMoments(
            np.take(self.count, 0, axis=axis),
            np.take(self.mean, 0, axis=axis + 1),
            np.take(self.comoment, 0, axis=axis + 2),
        )
        for i in range(1, self.count.shape[axis]):
            out = out.merge(
                _PowerMoments(
                    np.take(self.count, i, axis=axis),
                    np.take(self.mean, i, axis=axis + 1),
                    np.take(self.comoment, i, axis=axis + 2),
                )
            )
        return out


def _gradients(k: dict[int, np.ndarray]) -> np.ndarray:
    """Gradients g (4 statistics × 4 powers) of the linearised statistics w.r.t. ⟨(x − μ)^q⟩.

    With m_p the central moments at the pooled mean μ: mean → (1, 0, 0, 0);
    κ2 → (0, 1, 0, 0); a3 = m3/m2^{3/2} → [(−3 m2, 0, 1, 0) − (3/2)(m3/m2)(0, 1, 0, 0)]/m2^{3/2};
    a4 = m4/m2² − 3 → [(−4 m3, 0, 0, 1) − 2 (m4/m2)(0, 1, 0, 0)]/m2². The −3 m2, −4 m3
    terms are the effect of estimating μ.
    """
    m2, m3 = k[2], k[3]
    m4 = k[4] + 3 * m2**2
    zero, one = np.zeros_like(m2), np.ones_like(m2)
    s3 = _safe_divide(1.0, m2**1.5)
    s4 = _safe_divide(1.0, m2**2)
    return np.stack(
        [
            np.stack([one, zero, zero, zero]),
            np.stack([zero, one, zero, zero]),
            np.stack([-3 * m2 * s3, -1.5 * m3 * s3 * _safe_divide(1.0, m2), s3, zero]),
            np.stack([-4 * m3 * s4, -2 * m4 * s4 * _safe_divide(1.0, m2), zero, s4]),
        ]
    )


class BatchStatistics:
    """Pooled mean, variance, skewness and kurtosis with standard errors from batch means.

    Parameters
    ----------
    shape : sequence of int
        Shape of one sample, e.g. ``(R, N)`` (realisations × nodes).
    batch_length : int
        Samples per batch; choose it >= ~20 integrated autocorrelation times.
    realisation_axis : int or None
        Axis of ``shape`` that indexes independent realisations, pooled in
        :meth:`result` (default 0); None pools over batches only.

    Notes
    -----
    *Estimates.* The pooled values are the plug-in cumulants of all samples received
    (all batches, the unfinished one included, all realisations): bias O(τ_int/T) for
    a total duration T, not the larger O(τ_int/L) of an average of batch estimates
    (L = batch duration).

    *Standard errors* (batch means of the linearised statistics). Each finished
    (batch, realisation) unit b gives the averages z_b,q = ⟨(x − μ)^q⟩_b, q = 1..4,
    about the *pooled* mean μ (accumulated about a fixed reference c and shifted
    exactly to μ at the end). Each statistic θ = f(moments) is linearised at the
    pooled values, θ_b = g·z_b (see ``_gradients``), and stderr = std_b(θ_b)/√B over
    the B units. This is the usual "std of batch estimates/√B" to first order, without
    its O(τ_int/L) bias from removing each batch's own mean (−9% in the squared error
    of an AR(1) variance at φ = 0.8, L = 22 τ_int) or the nonlinearity bias of short-
    batch skewness and kurtosis. What remains is the batch-means bias from the
    correlation of neighbouring batches, ≈ −τ_int/L (−2% for the AR(1) mean at
    L = 22 τ_int): use batches of >= 20 τ_int. The linearisation needs many effective
    samples per pooled estimate: for Lévy OU noise with a4 = 1.2, runs of 400 τ0
    (~200 effective samples) give kurtosis error bars ~10% low (20% in stderr²), runs of
    6,400 τ0 calibrated ones; ensembles of R realisations pool R times more.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> stats = BatchStatistics((8, 2), batch_length=100)
    >>> stats.update(rng.standard_normal((1000, 8, 2)))
    >>> r = stats.result()
    >>> r["variance"].shape, r["n_batches"]
    ((2,), 80)
    """

    def __init__(
        self, shape: Sequence[int], batch_length: int, realisation_axis: int | None = 0
    ) -> None:
        self.shape = tuple(int(s) for s in np.atleast_1d(shape))
        if int(batch_length) != batch_length or batch_length < 2:
            raise ValueError(f"batch_length must be an integer >= 2, got {batch_length!r}")
        ndim = len(self.shape)
        if realisation_axis is not None and not -ndim <= realisation_axis < ndim:
            raise ValueError(
                f"realisation_axis must be None or an axis of shape {self.shape}, "
                f"got {realisation_axis!r}"
            )
        self.batch_length = int(batch_length)
        self.realisation_axis = None if realisation_axis is None else realisation_axis % ndim
        self._finished = MomentAccumulator.empty(self.shape)
        self._current = MomentAccumulator.empty(self.shape)
        self._current_length = 0
        self._reference: np.ndarray | None = None
        self._units = _PowerMoments.empty(self.shape)

    def update(self, block: np.ndarray) -> None:
        """Add samples ``block`` of shape ``(B, *shape)``, any B, split into batches."""
        block = np.asarray(block, dtype=np.float64)
        if block.shape[1:] != self.shape:
            raise ValueError(f"block must have shape (B, *{self.shape}), got {block.shape}")
        if block.shape[0] == 0:
            return
        if self._reference is None:
            self._reference = block[0].copy()
        start = 0
        if self._current_length > 0:
            start = min(self.batch_length - self._current_length, block.shape[0])
            self._current.update(block[:start])
            self._current_length += start
            if self._current_length == self.batch_length:
                c = self._current
                self._finish(
                    MomentAccumulator(
                        c.count[None], c.mean[None], c.m2[None], c.m3[None], c.m4[None]
                    )
                )
                self._current = MomentAccumulator.empty(self.shape)
                self._current_length = 0
        n_full = (block.shape[0] - start) // self.batch_length
        if n_full:
            stop = start + n_full * self.batch_length
            full = block[start:stop].reshape(n_full, self.batch_length, *self.shape)
            centre = self._finished.mean if self._finished.count.flat[0] > 0 else None
            self._finish(MomentAccumulator.from_block(full, axis=1, centre=centre))
            start = stop
        if start < block.shape[0]:
            self._current = self._current.merge(MomentAccumulator.from_block(block[start:]))
            self._current_length += block.shape[0] - start

    def add_batch(self, batch: MomentAccumulator) -> None:
        """Add one batch of samples reduced elsewhere (e.g. in a compiled kernel).

        Parameters
        ----------
        batch : MomentAccumulator
            Moments of ``shape`` with the same count n per element: n =
            ``batch_length`` is a finished batch (pooled and a unit of the standard
            errors); 0 < n < ``batch_length`` is an unfinished one, which enters the
            pooled moments only and can be completed by :meth:`update` (or ends the
            stream).

        Raises
        ------
        ValueError
            On a wrong shape or count, or while an unfinished batch is pending.

        Notes
        -----
        Equivalent to :meth:`update` with the batch's samples, up to rounding.
        """
        if batch.shape != self.shape:
            raise ValueError(f"batch must have shape {self.shape}, got {batch.shape}")
        counts = np.unique(batch.count)
        if counts.size != 1 or not 0 < counts[0] <= self.batch_length:
            raise ValueError(
                f"batch must hold the same count in 1..{self.batch_length} per element"
            )
        if self._current_length > 0:
            raise ValueError("an unfinished batch is pending")
        n = int(counts[0])
        if self._reference is None:
            self._reference = batch.mean.copy()
        if n < self.batch_length:
            self._current = MomentAccumulator(
                batch.count.copy(),
                batch.mean.copy(),
                batch.m2.copy(),
                batch.m3.copy(),
                batch.m4.copy(),
            )
            self._current_length = n
            return
        self._finish(
            MomentAccumulator(
                batch.count[None],
                batch.mean[None],
                batch.m2[None],
                batch.m3[None],
                batch.m4[None],
            )
        )

    def merge(self, other: BatchStatistics) -> BatchStatistics:
        """Combine two statistics of the same layout (e.g. two jobs).

        The unfinished batches of both enter the pooled moments but not the standard
        errors; the merged object starts a new batch.
        """
        layout = (self.shape, self.batch_length, self.realisation_axis)
        if (other.shape, other.batch_length, other.realisation_axis) != layout:
            raise ValueError(
                "can only merge BatchStatistics of equal shape, batch_length and realisation_axis"
            )
        merged = BatchStatistics(self.shape, self.batch_length, self.realisation_axis)
        merged._finished = self._all().merge(other._all())
        if self._reference is None or other._reference is None:
            source = self if other._reference is None else other
            merged._reference, merged._units = source._reference, source._units
        else:
            merged._reference = self._reference
            moved = other._units.shifted(self._reference - other._reference)
            merged._units = self._units.merge(moved)
        return merged

    def result(self) -> dict[str, np.ndarray | int]:
        """Pooled estimates and standard errors.

        Returns
        -------
        dict
            ``mean``, ``variance``, ``skewness``, ``kurtosis`` (excess) and the
            ``*_stderr`` of each (arrays of ``shape`` without the realisation axis);
            ``count`` (samples pooled per element, array) and ``n_batches`` (int: the
            number B of finished batch units, the same for every element). Standard
            errors are NaN for B < 2.
        """
        all_samples = self._all()
        reference = np.zeros(self.shape) if self._reference is None else self._reference
        if self.realisation_axis is None:
            pooled = all_samples
            units = self._units.shifted(pooled.mean - reference)
        else:
            # move every realisation's units to the mean pooled over realisations, then pool
            axis = self.realisation_axis
            pooled = all_samples.reduce(axis)
            target = np.broadcast_to(np.expand_dims(pooled.mean, axis), self.shape)
            units = self._units.shifted(target - reference).reduce(axis)
        k = pooled.cumulants()
        skew, kurt = pooled.standardized()
        grad = _gradients(k)  # (4 statistics, 4 powers, *shape)
        variance = np.einsum("sp...,pq...,sq...->s...", grad, units.comoment, grad)
        b = units.count
        stderr = np.sqrt(np.maximum(_safe_divide(variance, (b - 1) * b), 0.0))
        out: dict[str, np.ndarray | int] = dict(zip(_NAMES, (k[1], k[2], skew, kurt), strict=True))
        for i, name in enumerate(_NAMES):
            out[f"{name}_stderr"] = stderr[i]
        out["count"] = pooled.count
        out["n_batches"] = int(b.flat[0]) if b.size else 0
        return out

    def moments(self) -> MomentAccumulator:
        """The pooled moments of every sample received, per element of ``shape``.

        Not reduced over the realisation axis (e.g. for a jackknife over realisations).
        """
        return self._all()

    def _all(self) -> MomentAccumulator:
        return self._finished.merge(self._current)

    def _finish(self, batches: MomentAccumulator) -> None:
        """Fold finished batches (leading axis: batch) into the pooled moments and units."""
        self._finished = self._finished.merge(batches.reduce(0))
        self._units = self._units.merge(
            _PowerMoments.from_units(_power_means(batches, self._reference))
        )
