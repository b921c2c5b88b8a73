"""The common-mode-corrected standardized cumulants of one job, with jackknife errors.

All nodes of a job see the same realisation of the sources' noise. When τ0 is long the
angles follow the noise quasi-statically, δ_i(t) ≈ Σ_s G̃1(s, i) δP_s(t), so every
node's measured skewness and kurtosis carry the same sampling error as the realised
noise's: a run with a few hundred independent noise values measures a3 ± 0.1 at every
node at once. Dividing by what the realised noise implies at the node, and multiplying
by what the injected noise implies, removes that shared error:

    corrected skewness_i = skewness_i · ρ3_i(κ) / ρ3_i(κ̂),
    corrected kurtosis_i = kurtosis_i · ρ4_i(κ) / ρ4_i(κ̂),

with the sum over independent sources of the long-τ0 limit (paper ``eq_moments``)

    ρ3_i(κ) = Σ_s κ3,s G̃_si³ / (Σ_s κ2,s G̃_si²)^{3/2},
    ρ4_i(κ) = Σ_s κ4,s G̃_si⁴ / (Σ_s κ2,s G̃_si²)²,

κ the injected and κ̂ the realised cumulants of each source's held step values. At
M = 1 the ratio is a3/â3 (a4/â4) at every node: the measured cumulants divided by the
realised noise's, rescaled to the injected value. The corrected values therefore sit on
the same axis as the theory. The linear theory's cumulants are linear in each source's
cumulants, so at long τ0 the correction is exact; at short τ0 the realised noise
cumulants come from ~duration/τ0 independent values per realisation and the factor is
≈ 1.
"""

from __future__ import annotations

import numpy as np

from ._moments import MomentAccumulator, _safe_divide

__all__ = ["common_mode_corrected", "leave_one_out", "realised_standardized"]


def realised_standardized(
    green: np.ndarray, kappa: dict[int, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """ρ3_i and ρ4_i: a node's long-τ0 skewness and excess kurtosis from its sources' cumulants.

    Parameters
    ----------
    green : ndarray (M, N)
        Quasi-static responses G̃1(s, i) (pu⁻¹), e.g.
        :func:`gridnoise.theory.damped_green_function`.
    kappa : dict of int to array_like
        ``{2: κ2, 3: κ3, 4: κ4}`` of each source's noise (pu^p), shape (M,) or (M, K)
        (K estimates, e.g. leave-one-out ones), or scalars for identical sources.

    Returns
    -------
    rho3, rho4 : ndarray (N,) or (N, K)
        Dimensionless; NaN where every G̃1(s, i) vanishes.

    Examples
    --------
    One source: the node inherits the source's standardized cumulants (up to the sign
    of G̃1 for the skewness).

    >>> g = np.array([[2.0, -1.0]])
    >>> rho3, rho4 = realised_standardized(g, {2: 1.0, 3: 0.5, 4: 3.0})
    >>> rho3.tolist(), rho4.tolist()
    ([0.5, -0.5], [3.0, 3.0])
    """
    g = np.asarray(green, dtype=np.float64)
    m = g.shape[0]
    k2, k3, k4 = (_per_source(kappa[p], m) for p in (2, 3, 4))
    s2 = np.einsum("sn,s...->n...", g**2, k2)
    s3 = np.einsum("sn,s...->n...", g**3, k3)
    s4 = np.einsum("sn,s...->n...", g**4, k4)
    return _safe_divide(s3, s2**1.5), _safe_divide(s4, s2**2)


def _per_source(value, m: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    return np.full(m, float(arr)) if arr.ndim == 0 else arr


_FIELDS = ("count", "mean", "m2", "m3", "m4")


def leave_one_out(acc: MomentAccumulator, axis: int = -1) -> MomentAccumulator:
    """The moments of all elements along ``axis`` but one, for each one left out.

    Returns an accumulator whose ``axis`` (moved last) indexes the element left out,
    built exactly from prefix and suffix merges (no subtraction of sums).
    """
    axis = axis % len(acc.shape)
    parts = [
        MomentAccumulator(*(np.take(getattr(acc, k), r, axis=axis) for k in _FIELDS))
        for r in range(acc.shape[axis])
    ]
    rest = acc.shape[:axis] + acc.shape[axis + 1 :]
    prefix = [MomentAccumulator.empty(rest)]
    for part in parts[:-1]:
        prefix.append(prefix[-1].merge(part))
    suffix = [MomentAccumulator.empty(rest)]
    for part in reversed(parts[1:]):
        suffix.append(suffix[-1].merge(part))
    loo = [p.merge(s) for p, s in zip(prefix, reversed(suffix), strict=True)]
    return MomentAccumulator(*(np.stack([getattr(a, k) for a in loo], axis=-1) for k in _FIELDS))


def _jackknife_stderr(estimates: np.ndarray) -> np.ndarray:
    """sqrt((K − 1)/K Σ_k (θ_k − θ̄)²) over the last axis (NaN for K < 2 or NaN entries)."""
    k = estimates.shape[-1]
    if k < 2:
        return np.full(estimates.shape[:-1], np.nan)
    dev = estimates - estimates.mean(axis=-1, keepdims=True)
    return np.sqrt((k - 1) / k * (dev**2).sum(axis=-1))


def _corrected(node: MomentAccumulator, noise: MomentAccumulator, green, target):
    skew, kurt = node.standardized()
    k = noise.cumulants()
    real3, real4 = realised_standardized(green, k)
    want3, want4 = realised_standardized(green, target)
    if real3.ndim > want3.ndim:  # leave-one-out estimates on the last axis
        want3, want4 = want3[..., None], want4[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        c3 = np.where(want3 != 0, skew * want3 / real3, np.nan)
        c4 = np.where(want4 != 0, kurt * want4 / real4, np.nan)
    return c3, c4


def common_mode_corrected(
    node: MomentAccumulator,
    noise: MomentAccumulator,
    green: np.ndarray,
    target: dict[int, float | np.ndarray],
) -> dict[str, np.ndarray]:
    """Corrected skewness and excess kurtosis per node, with jackknife standard errors.

    Parameters
    ----------
    node : MomentAccumulator, shape (N, R)
        Per node and realisation, the moments of the sampled angle deviation (rad).
    noise : MomentAccumulator, shape (M, R)
        Per source and realisation, the moments of the noise values the simulation
        integrated (held step values δP, pu), over the same sampled span.
    green : ndarray (M, N)
        Quasi-static responses G̃1(s, i) of the sources (pu⁻¹).
    target : dict of int to float or ndarray (M,)
        The injected noise's ``{2: κ2, 3: κ3, 4: κ4}`` of the held values (pu^p), e.g.
        ``NoiseProcess.step_average_cumulants(dt)``.

    Returns
    -------
    dict of str to ndarray (N,)
        ``corrected_skewness``, ``corrected_kurtosis`` (dimensionless; NaN where the
        injected ρ3 or ρ4 vanishes, e.g. Gaussian noise) and their ``*_stderr``: the
        delete-one-realisation jackknife, which keeps the correlation between a node's
        cumulants and the noise's (NaN for R < 2).
    """
    c3, c4 = _corrected(node.reduce(1), noise.reduce(1), green, target)
    j3, j4 = _corrected(leave_one_out(node, 1), leave_one_out(noise, 1), green, target)
    return {
        "corrected_skewness": c3,
        "corrected_kurtosis": c4,
        "corrected_skewness_stderr": _jackknife_stderr(j3),
        "corrected_kurtosis_stderr": _jackknife_stderr(j4),
    }
