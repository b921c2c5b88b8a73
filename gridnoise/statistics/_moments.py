"""Streaming central moments, merged exactly (Pébay 2008 pairwise updates)."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

logger = logging.getLogger(__name__)

__all__ = ["MomentAccumulator"]


_BLOCK = 512  # columns per cache block of _block_moments


@numba.njit(cache=True)
def _block_moments(
    x: np.ndarray, centre: np.ndarray, two_pass: bool
) -> tuple[np.ndarray, ...]:  # pragma: no cover - compiled
    """Mean and central sums M2, M3, M4 over axis 1 of x, shape (outer, n, inner).

    Sums of d^p, d = x − c, shifted exactly to the mean c + r, r = Σd/n. The centre c
    is the first-pass mean (``two_pass``) or the given ``centre`` (outer, inner), e.g.
    the running mean of an accumulator, which saves a read of x; both are accurate
    when |r| is at most ~σ. The loops over the inner elements are fused (3–7× the
    speed of the numpy expressions).
    """
    outer, n, inner = x.shape
    mean = np.empty((outer, inner))
    m2 = np.empty((outer, inner))
    m3 = np.empty((outer, inner))
    m4 = np.empty((outer, inner))
    blk = _BLOCK
    c = np.empty(blk)
    s1 = np.empty(blk)
    s2 = np.empty(blk)
    s3 = np.empty(blk)
    s4 = np.empty(blk)
    for o in range(outer):
        # column blocks keep the five running sums in L1 cache and 1-D row slices let the
        # inner loops vectorise; every element is summed in the same order as unblocked
        for j0 in range(0, inner, blk):
            w = min(blk, inner - j0)
            if two_pass:
                c[:w] = 0.0
                for i in range(n):
                    xi = x[o, i, j0 : j0 + w]
                    for j in range(w):
                        c[j] += xi[j]
                for j in range(w):
                    c[j] /= n
            else:
                c[:w] = centre[o, j0 : j0 + w]
            s1[:w] = 0.0
            s2[:w] = 0.0
            s3[:w] = 0.0
            s4[:w] = 0.0
            for i in range(n):
                xi = x[o, i, j0 : j0 + w]
                for j in range(w):
                    d = xi[j] - c[j]
                    d2 = d * d
                    s1[j] += d
                    s2[j] += d2
                    s3[j] += d2 * d
                    s4[j] += d2 * d2
            for j in range(w):
                r = s1[j] / n
                k = j0 + j
                mean[o, k] = c[j] + r
                m2[o, k] = max(s2[j] - n * r * r, 0.0)
                m3[o, k] = s3[j] - 3.0 * r * s2[j] + 2.0 * n * r * r * r
                m4[o, k] = max(s4[j] - 4.0 * r * s3[j] + 6.0 * r * r * s2[j] - 3.0 * n * r**4, 0.0)
    return mean, m2, m3, m4


@numba.njit(cache=True)
def _shift_sums(n, c, s1, s2, s3, s4):  # pragma: no cover - compiled
    """Mean and central sums from sums of d^p about a centre c (1-D arrays, n > 0).

    The same exact shift to the mean c + r, r = Σd/n, as :func:`_block_moments`.
    """
    size = c.shape[0]
    mean = np.empty(size)
    m2 = np.empty(size)
    m3 = np.empty(size)
    m4 = np.empty(size)
    for k in range(size):
        r = s1[k] / n
        mean[k] = c[k] + r
        m2[k] = max(s2[k] - n * r * r, 0.0)
        m3[k] = s3[k] - 3.0 * r * s2[k] + 2.0 * n * r * r * r
        m4[k] = max(s4[k] - 4.0 * r * s3[k] + 6.0 * r * r * s2[k] - 3.0 * n * r**4, 0.0)
    return mean, m2, m3, m4


@numba.njit(cache=True, inline="always")
def _merge_one(na, ma, a2, a3, a4, nb, mb, b2, b3, b4):  # pragma: no cover - compiled
    """Pébay's pairwise update for one element; returns (n, mean, M2, M3, M4)."""
    n = na + nb
    if n == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    delta = mb - ma
    inv = 1.0 / n
    nab = na * nb * inv
    d2 = delta * delta
    mean = ma + delta * nb * inv
    m2 = a2 + b2 + d2 * nab
    m3 = a3 + b3 + d2 * delta * nab * (na - nb) * inv + 3.0 * delta * (na * b2 - nb * a2) * inv
    m4 = (
        a4
        + b4
        + d2 * d2 * nab * (na * na - na * nb + nb * nb) * inv * inv
        + 6.0 * d2 * (na * na * b2 + nb * nb * a2) * inv * inv
        + 4.0 * delta * (na * b3 - nb * a3) * inv
    )
    return n, mean, m2, m3, m4


@numba.njit(cache=True)
def _merge_rows(n, mean, m2, m3, m4):  # pragma: no cover - compiled
    """Merge the rows of (G, M) arrays one after the other into (M,) arrays."""
    groups, size = n.shape
    on, om, o2, o3, o4 = n[0].copy(), mean[0].copy(), m2[0].copy(), m3[0].copy(), m4[0].copy()
    for g in range(1, groups):
        for j in range(size):
            on[j], om[j], o2[j], o3[j], o4[j] = _merge_one(
                on[j], om[j], o2[j], o3[j], o4[j], n[g, j], mean[g, j], m2[g, j], m3[g, j], m4[g, j]
            )
    return on, om, o2, o3, o4


def _readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a``: the centre of :func:`_block_moments` always has the same
    numba type (a read-only array), so the kernel compiles once, not once per flag."""
    a = a.view()
    a.flags.writeable = False
    return a


def _safe_divide(numerator: np.ndarray, denominator: np.ndarray) -> np.ndarray:
    """numerator/denominator, NaN where the denominator is not > 0 (no warning)."""
    numerator, denominator = np.broadcast_arrays(
        np.asarray(numerator, dtype=np.float64), np.asarray(denominator, dtype=np.float64)
    )
    out = np.full(numerator.shape, np.nan)
    np.divide(numerator, denominator, out=out, where=denominator > 0)
    return out


@dataclass
class MomentAccumulator:
    """Count, mean and central sums M2, M3, M4 of samples, per element of ``shape``.

    Parameters
    ----------
    count : numpy.ndarray or float
        Number of samples n (broadcast to the shape of ``mean``).
    mean : numpy.ndarray
        Sample mean (unit of the samples, e.g. rad).
    m2, m3, m4 : numpy.ndarray
        Central sums M_p = Σ (x − mean)^p (unit^p).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x = rng.standard_normal((1000, 3))
    >>> acc = MomentAccumulator.from_block(x[:400])
    >>> acc.update(x[400:])
    >>> bool(np.allclose(acc.cumulants()[2], x.var(axis=0)))
    True
    """

    count: np.ndarray | float
    mean: np.ndarray
    m2: np.ndarray
    m3: np.ndarray
    m4: np.ndarray

    def __post_init__(self) -> None:
        self.mean = np.asarray(self.mean, dtype=np.float64)
        self.count = np.broadcast_to(
            np.asarray(self.count, dtype=np.float64), self.mean.shape
        ).copy()
        for name in ("m2", "m3", "m4"):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != self.mean.shape:
                raise ValueError(f"{name} must have shape {self.mean.shape}, got {value.shape}")
            setattr(self, name, value)

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the accumulated elements."""
        return self.mean.shape

    @classmethod
    def empty(cls, shape: int | Sequence[int]) -> MomentAccumulator:
        """An accumulator with no samples (n = 0) for elements of ``shape``."""
        zeros = np.zeros(shape)
        return cls(zeros.copy(), zeros.copy(), zeros.copy(), zeros.copy(), zeros.copy())

    @classmethod
    def from_block(
        cls, block: np.ndarray, axis: int = 0, centre: np.ndarray | None = None
    ) -> MomentAccumulator:
        """Moments of the samples of ``block`` along ``axis`` (corrected two-pass).

        Parameters
        ----------
        block : numpy.ndarray
            Samples; ``axis`` runs over samples, the other axes over elements.
        axis : int
            Sample axis.
        centre : numpy.ndarray, optional
            A guess of each element's mean (e.g. a running mean), broadcast to the
            element shape, used instead of a first pass over the block; if it is
            further than one standard deviation from the block mean for any element,
            the block is reduced by two passes instead.

        Notes
        -----
        With c the first-pass mean (or ``centre``) and d = x − c (exact when x is
        close to c),
        r = Σd/n, the sums are shifted exactly to the mean c + r:
        M2 = Σd² − n r², M3 = Σd³ − 3r Σd² + 2n r³,
        M4 = Σd⁴ − 4r Σd³ + 6r² Σd² − 3n r⁴.
        """
        block = np.asarray(block, dtype=np.float64)
        axis = axis % block.ndim
        shape = block.shape[:axis] + block.shape[axis + 1 :]
        n = block.shape[axis]
        if n == 0:
            return cls.empty(shape)
        outer = int(np.prod(block.shape[:axis], dtype=np.int64))
        view = np.ascontiguousarray(block).reshape(outer, n, -1)
        if centre is not None:
            c = np.broadcast_to(np.asarray(centre, dtype=np.float64), shape).reshape(outer, -1)
            c = _readonly(np.ascontiguousarray(c))
            mean, m2, m3, m4 = (a.reshape(shape) for a in _block_moments(view, c, False))
            offset = (mean - np.broadcast_to(centre, shape)) ** 2
            if np.all(offset <= m2 / n):  # the centre was within σ: accurate, keep
                return cls(float(n), mean, m2, m3, m4)
        empty = _readonly(np.zeros((0, 0)))
        mean, m2, m3, m4 = (a.reshape(shape) for a in _block_moments(view, empty, True))
        return cls(float(n), mean, m2, m3, m4)

    @classmethod
    def from_sums(
        cls,
        count: int,
        centre: np.ndarray,
        s1: np.ndarray,
        s2: np.ndarray,
        s3: np.ndarray,
        s4: np.ndarray,
    ) -> MomentAccumulator:
        """Moments of ``count`` samples per element from their sums about a centre.

        Parameters
        ----------
        count : int
            Number of samples n >= 1 (the same for every element).
        centre : numpy.ndarray
            The centre c of each element; accurate when it is within ~one standard
            deviation of the samples' mean (e.g. the previous batch's mean).
        s1, s2, s3, s4 : numpy.ndarray
            Σd, Σd², Σd³, Σd⁴ of d = x − c, shape of ``centre``.

        Returns
        -------
        MomentAccumulator

        Notes
        -----
        The exact shift of :meth:`from_block`: with r = Σd/n the mean is c + r and
        M2 = Σd² − n r², M3 = Σd³ − 3r Σd² + 2n r³, M4 = Σd⁴ − 4r Σd³ + 6r² Σd² − 3n r⁴.
        """
        if int(count) != count or count < 1:
            raise ValueError(f"count must be an integer >= 1, got {count!r}")
        centre = np.asarray(centre, dtype=np.float64)
        shape = centre.shape
        flat = [
            np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=np.float64), shape)).ravel()
            for a in (centre, s1, s2, s3, s4)
        ]
        mean, m2, m3, m4 = (a.reshape(shape) for a in _shift_sums(float(count), *flat))
        return cls(float(count), mean, m2, m3, m4)

    def update(self, block: np.ndarray, axis: int = 0) -> None:
        """Merge the samples of ``block`` (shape ``(B, *shape)`` for ``axis=0``) in place.

        Once every element has samples, the block's sums are taken about the running
        mean (one pass over the block instead of two).
        """
        centre = self.mean if np.all(self.count > 0) else None
        merged = self.merge(MomentAccumulator.from_block(block, axis=axis, centre=centre))
        self.count, self.mean = merged.count, merged.mean
        self.m2, self.m3, self.m4 = merged.m2, merged.m3, merged.m4

    def merge(self, other: MomentAccumulator) -> MomentAccumulator:
        """Pairwise combination (Pébay 2008, eqs. 3.1–3.4): the moments of the union.

        Notes
        -----
        With n = na + nb and δ = mean_b − mean_a:
        M2 = M2a + M2b + δ² na nb/n,
        M3 = M3a + M3b + δ³ na nb (na − nb)/n² + 3δ (na M2b − nb M2a)/n,
        M4 = M4a + M4b + δ⁴ na nb (na² − na nb + nb²)/n³
        + 6δ² (na² M2b + nb² M2a)/n² + 4δ (na M3b − nb M3a)/n.
        """
        if other.shape != self.shape:
            raise ValueError(f"cannot merge shapes {self.shape} and {other.shape}")
        rows = [
            np.stack([np.ravel(getattr(acc, name)) for acc in (self, other)])
            for name in ("count", "mean", "m2", "m3", "m4")
        ]
        return MomentAccumulator(*(a.reshape(self.shape) for a in _merge_rows(*rows)))

    def reduce(self, axis: int | Sequence[int]) -> MomentAccumulator:
        """Merge the elements along ``axis`` (e.g. pool realisations: (R, N) → (N,)).

        Notes
        -----
        Repeated :meth:`merge` of the slices along ``axis``, in index order, compiled.
        """
        axes = tuple(sorted({int(a) % self.mean.ndim for a in np.atleast_1d(axis)}))
        keep = [i for i in range(self.mean.ndim) if i not in axes]
        shape = tuple(self.shape[i] for i in keep)
        rows = [  # C order always: one compiled specialisation of _merge_rows
            np.ascontiguousarray(
                np.moveaxis(getattr(self, name), axes, list(range(len(axes)))).reshape(
                    -1, max(1, int(np.prod(shape, dtype=np.int64)))
                )
            )
            for name in ("count", "mean", "m2", "m3", "m4")
        ]
        return MomentAccumulator(*(a.reshape(shape) for a in _merge_rows(*rows)))

    def cumulants(self, unbiased: bool = False) -> dict[int, np.ndarray]:
        """Cumulant estimates κ1 (the mean), κ2, κ3, κ4 per element.

        Parameters
        ----------
        unbiased : bool
            False (default): plug-in estimators κ2 = M2/n, κ3 = M3/n,
            κ4 = M4/n − 3 (M2/n)², the cumulants of the empirical law; their bias is
            O(τ_int/(n dt)) for samples correlated over τ_int. True: Fisher's
            k-statistics, unbiased for independent samples (needs n >= 4).

        Returns
        -------
        dict of int to numpy.ndarray
            ``{1: κ1, 2: κ2, 3: κ3, 4: κ4}`` (unit^p); NaN where n is too small.
        """
        n = self.count
        if not unbiased:
            k2 = _safe_divide(self.m2, n)
            return {
                1: self.mean,
                2: k2,
                3: _safe_divide(self.m3, n),
                4: _safe_divide(self.m4, n) - 3 * k2**2,
            }
        k2 = _safe_divide(self.m2, n - 1)
        k3 = _safe_divide(n * self.m3, (n - 1) * (n - 2))
        num4 = n * ((n + 1) * self.m4 - 3 * (n - 1) * _safe_divide(self.m2**2, n))
        return {1: self.mean, 2: k2, 3: k3, 4: _safe_divide(num4, (n - 1) * (n - 2) * (n - 3))}

    def standardized(self, unbiased: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Skewness κ3/κ2^1.5 and excess kurtosis κ4/κ2² (NaN where κ2 = 0)."""
        k = self.cumulants(unbiased=unbiased)
        return _safe_divide(k[3], k[2] ** 1.5), _safe_divide(k[4], k[2] ** 2)
