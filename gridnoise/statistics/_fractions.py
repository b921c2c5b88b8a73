"""Pooled event fractions and rates with standard errors from batch means."""

from __future__ import annotations

import numpy as np

from ._moments import _safe_divide

__all__ = ["BatchFractions"]


class BatchFractions:
    """Fraction of samples with an event (or events per unit), per element, pooled.

    Each batch hands, per element and realisation, the number of events and the number
    of trials (samples, or sample intervals for crossings). The estimate is the pooled
    ratio Σ events / Σ trials over batches and realisations; its standard error is the
    spread of the finished (batch, realisation) ratios p_b over the B units,
    sqrt(Σ (p_b − p̄)² / ((B − 1) B)) (batch means: batches long against the correlation
    time are nearly independent). An unfinished last batch enters the estimate only.

    Parameters
    ----------
    shape : tuple of int
        Element shape, realisations on ``realisation_axis`` (pooled in the result).
    realisation_axis : int

    Examples
    --------
    >>> acc = BatchFractions((2, 3), realisation_axis=1)
    >>> acc.add_batch(np.array([[1.0, 2, 3], [0, 0, 0]]), 10.0, finished=True)
    >>> acc.add_batch(np.array([[3.0, 2, 1], [0, 0, 0]]), 10.0, finished=True)
    >>> acc.result()[0].tolist()
    [0.2, 0.0]
    """

    def __init__(self, shape: tuple[int, ...], realisation_axis: int = 1) -> None:
        self.shape = tuple(shape)
        self.axis = realisation_axis
        self._events = np.zeros(self.shape)
        self._trials = np.zeros(self.shape)
        self._units = 0
        self._sum = np.zeros(self.shape)
        self._sum2 = np.zeros(self.shape)

    def add_batch(self, events: np.ndarray, trials: float, *, finished: bool) -> None:
        """Add one batch: ``events`` per element and realisation out of ``trials`` each."""
        events = np.asarray(events, dtype=np.float64)
        if events.shape != self.shape:
            raise ValueError(f"events must have shape {self.shape}, got {events.shape}")
        if trials <= 0:
            return
        self._events += events
        self._trials += trials
        if finished:
            p = events / trials
            self._units += 1
            self._sum += p
            self._sum2 += p * p

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """Pooled ratio and its standard error (NaN with fewer than 2 units), per element."""
        ratio = _safe_divide(self._events.sum(self.axis), self._trials.sum(self.axis))
        b = self._units * self.shape[self.axis]
        mean = self._sum.sum(self.axis) / max(b, 1)
        ss = np.maximum(self._sum2.sum(self.axis) - b * mean * mean, 0.0)
        stderr = np.sqrt(_safe_divide(ss, np.full(ratio.shape, float((b - 1) * b))))
        return ratio, stderr
