"""Impulse responses of the linearised swing equations driven through an OU filter.

The feed-in ``delta P_s`` at a source s is an OU process driven by a Lévy process
``Z_s``: ``d delta P = -delta P dt / tau0 + dZ``. The angle deviation of node i relative
to the network mean (paper ``eq:swinglin``) is then ``delta theta_i(t) = sum_s
int h_{s,i}(t - u) dZ_s(u)`` with the impulse response

``h_{s,i}(t) = sum_k Re[ Y_{ik} X_{ks} phi_k(t) ]``,

a sum over the non-zero modes k of the swing dynamics of output weights ``Y``, input
weights ``X`` and the scalar response ``phi_k`` of OU filter * mode. Three families:

* :class:`FirstOrderModes` — all ``m_i = 0``: modes of ``D^{-1/2} L D^{-1/2}`` (rates
  ``lambda~``), ``phi = exp[-1/tau0, -lambda~](t)``;
* :class:`SecondOrderModes` — ``m_i = mu d_i`` for all i (homogeneous m and d included):
  the same modes, each a damped oscillator ``mu c'' + c' + lambda~ c`` (paper
  ``eq:langevin2``, ``eq:calpha``), ``phi = exp[-1/tau0, rho+, rho-](t) / mu``;
* :class:`StateSpaceModes` — anything else: eigenvalues ``rho_k`` of the first-order
  system (angles of all nodes, frequencies of inertial nodes), ``phi = exp[-1/tau0, rho_k]``.

Each mode's ``phi`` is split as ``R0 exp(-t/tau0) + modal part``; the modal part decays at
the mode's own rates, so modes die out of the quadrature once negligible while their
OU part is carried by one vector per source. Modes whose poles nearly coincide (within
:data:`DEGENERATE_RTOL`) are never split and are evaluated by the stable divided
differences of :mod:`._expdd`.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ._expdd import dd2, dd3
from ._kernels import cosines
from ._modes import Modes

__all__ = ["FirstOrderModes", "SecondOrderModes", "StateSpaceModes", "state_space_modes"]

logger = logging.getLogger(__name__)

#: Relative pole separation below which a mode is not split into partial fractions
#: (the split costs ``eps / DEGENERATE_RTOL`` of relative accuracy).
DEGENERATE_RTOL = 1e-4
#: Eigenvector condition numbers above this are reported (relative error ~ eps * cond).
CONDITION_WARN = 1e8


def _separated(x, y) -> np.ndarray:
    """Whether nodes x, y are farther apart than ``DEGENERATE_RTOL`` of their size."""
    return np.abs(x - y) > DEGENERATE_RTOL * np.maximum(np.abs(x), np.abs(y))


@dataclasses.dataclass(frozen=True, eq=False)
class _Family:
    """Mode data shared by the three families (arrays of length K, the mode count).

    ``Y`` (N, K) and ``X`` (K, S) are real for the modal families and complex for the
    state-space one. ``decay`` is the slowest rate of the modal part (1/s), ``fastest``
    its fastest, ``frequency`` its angular frequency (rad/s), ``bound`` a bound on its
    modulus (s), ``r0_residue`` the coefficient ``R0`` of ``exp(-t/tau0)`` (zero where
    ``special``: never split).
    """

    r0: float
    Y: np.ndarray
    X: np.ndarray
    decay: np.ndarray
    fastest: np.ndarray
    frequency: np.ndarray
    bound: np.ndarray
    r0_residue: np.ndarray
    special: np.ndarray

    @property
    def is_complex(self) -> bool:
        return np.iscomplexobj(self.Y) or np.iscomplexobj(self.X)


@dataclasses.dataclass(frozen=True, eq=False)
class FirstOrderModes(_Family):
    """All nodes first order: ``c' + lambda~ c = forcing`` per mode."""

    rate: np.ndarray = None  # lambda~, 1/s

    def modal_part(self, t, idx):
        lam = self.rate[idx]
        return np.exp(-np.outer(t, lam)) / (self.r0 - lam)

    def full(self, t, idx):
        return dd2(-self.r0, -self.rate[idx][None, :], t[:, None]).real


@dataclasses.dataclass(frozen=True, eq=False)
class SecondOrderModes(_Family):
    """Uniform ``m_i/d_i = mu``: ``mu c'' + c' + lambda~ c = forcing`` per mode."""

    mu: float = 0.0
    rho_plus: np.ndarray = None  # slower pole (Im >= 0), 1/s
    rho_minus: np.ndarray = None
    res_plus: np.ndarray = None
    res_minus: np.ndarray = None

    def modal_part(self, t, idx):
        rp, rm = self.rho_plus[idx], self.rho_minus[idx]
        cp, cm = self.res_plus[idx], self.res_minus[idx]
        osc = rp.imag > 0
        out = np.empty((t.size, idx.size))
        if np.any(osc):
            # Re[c exp(rho t)] = |c| exp(Re rho t) cos(Im rho t + arg c): one cosine, and
            # one exponential per time where all oscillating modes decay alike (m/d uniform)
            rate = rp.real[osc]
            if np.all(rate == rate[0]):
                envelope = np.exp(t * rate[0])[:, None]
            else:
                envelope = np.exp(np.outer(t, rate))
            c = 2.0 * cp[osc]
            wave = np.empty((t.size, rate.size))
            cosines(
                np.ascontiguousarray(t, dtype=float), rp.imag[osc], np.angle(c), np.abs(c), wave
            )
            wave *= envelope
            if np.all(osc):
                return wave
            out[:, osc] = wave
        if not np.all(osc):
            real = ~osc
            out[:, real] = (
                np.exp(np.outer(t, rp.real[real])) * cp.real[real]
                + np.exp(np.outer(t, rm.real[real])) * cm.real[real]
            )
        return out

    def full(self, t, idx):
        tt = t[:, None]
        return (
            dd3(-self.r0, self.rho_plus[idx][None, :], self.rho_minus[idx][None, :], tt).real
            / self.mu
        )


@dataclasses.dataclass(frozen=True, eq=False)
class StateSpaceModes(_Family):
    """Eigenvalues ``rho_k`` of the first-order swing system (one per conjugate pair)."""

    rho: np.ndarray = None
    condition: float = 1.0

    def modal_part(self, t, idx):
        rho = self.rho[idx]
        return np.exp(np.outer(t, rho)) / (rho + self.r0)

    def full(self, t, idx):
        return dd2(-self.r0, self.rho[idx][None, :], t[:, None])


# ------------------------------------------------------------------------------ builders


def first_order_modes(modes: Modes, scale: float, tau0: float, sources) -> FirstOrderModes:
    """Family for ``m = 0``: ``modes`` of ``W^{-1/2} L W^{-1/2}`` with ``d = scale * w``."""
    r0 = 1.0 / tau0
    rate = modes.eigenvalues / scale
    Y, X = _modal_weights(modes, scale, sources)
    sep = _separated(rate, r0)
    gap = np.where(sep, np.abs(r0 - rate), 1.0)
    bound = np.where(sep, 1.0 / gap, 1.0 / (np.e * np.minimum(rate, r0)))
    return FirstOrderModes(
        r0=r0,
        Y=Y,
        X=X,
        decay=np.where(sep, rate, np.minimum(rate, r0)),
        fastest=rate,
        frequency=np.zeros_like(rate),
        bound=bound,
        r0_residue=np.where(sep, 1.0 / np.where(sep, rate - r0, 1.0), 0.0),
        special=~sep,
        rate=rate,
    )


def second_order_modes(
    modes: Modes, scale: float, mu: float, tau0: float, sources
) -> SecondOrderModes:
    """Family for ``m_i = mu d_i``, ``d = scale * w`` (``mu = m/d`` in s)."""
    r0 = 1.0 / tau0
    lam = modes.eigenvalues / scale
    disc = 1.0 - 4.0 * mu * lam
    over = disc >= 0.0
    sq = np.sqrt(np.abs(disc))
    rp = np.where(over, -2.0 * lam / (1.0 + sq), -0.5 / mu) + 1j * np.where(
        over, 0.0, 0.5 * sq / mu
    )
    rm = np.where(over, -(1.0 + sq) / (2.0 * mu), -0.5 / mu) - 1j * np.where(
        over, 0.0, 0.5 * sq / mu
    )
    sep = _separated(rp, rm) & _separated(rp, -r0) & _separated(rm, -r0)
    res_p = np.where(sep, 1.0, 0.0) / np.where(sep, mu * (rp + r0) * (rp - rm), 1.0)
    res_m = np.where(sep, 1.0, 0.0) / np.where(sep, mu * (rm + r0) * (rm - rp), 1.0)
    slow = np.minimum(-rp.real, r0)
    bound = np.where(
        sep,
        np.where(over, np.abs(res_p) + np.abs(res_m), 2.0 * np.abs(res_p)),
        2.0 / (mu * np.e**2 * slow**2),
    )
    Y, X = _modal_weights(modes, scale, sources)
    r0_res = np.where(sep, 1.0 / np.where(sep, mu * r0**2 - r0 + lam, 1.0), 0.0)
    return SecondOrderModes(
        r0=r0,
        Y=Y,
        X=X,
        decay=np.where(sep, -rp.real, slow),
        fastest=-rm.real,
        frequency=rp.imag.copy(),
        bound=bound,
        r0_residue=r0_res,
        special=~sep,
        mu=mu,
        rho_plus=rp,
        rho_minus=rm,
        res_plus=res_p,
        res_minus=res_m,
    )


def _modal_weights(modes: Modes, scale: float, sources):
    """``Y = P S^{-1/2} U`` (N, K) and ``X = U[s] / sqrt(d_s)`` (K, S) with ``d = scale * w``.

    ``sources``: node indices (S,), or injection patterns (N, S) (one column per source,
    the feed-in it puts at each node: ``X = U^T S^{-1/2} V``).
    """
    sq = np.sqrt(scale * modes.weights)
    Y = modes.eigenvectors / sq[:, None]
    Y = Y - Y.mean(axis=0)  # relative to the network mean (zero for uniform d)
    if sources.ndim == 2:  # injection patterns (N, S): X = U^T S^{-1/2} V
        X = (modes.eigenvectors / sq[:, None]).T @ sources
    else:
        X = (modes.eigenvectors[sources] / sq[sources, None]).T
    return Y, X


@dataclasses.dataclass(frozen=True, eq=False)
class StateSpaceSystem:
    """Eigendecomposition of the first-order swing system, reusable across tau0 and sources.

    Coordinates ``(sqrt(s_i) theta_i for all i, sqrt(m_i) omega_i for inertial i)`` with
    ``s_i = m_i`` (inertial) or ``d_i`` (first order), so that the coupling block is the
    symmetric ``S^{-1/2} L S^{-1/2}``. The zero eigenvalue (uniform rotation) is removed.
    """

    rho: np.ndarray  # (K,) eigenvalues with Im >= 0 (one per conjugate pair), 1/s
    Y: np.ndarray  # (N, K) output weights (pair weight 2 included), complex
    Vinv_input: np.ndarray  # (K, N) rows of V^{-1} on the input coordinates, / sqrt(s_i)
    condition: float
    #: (K,) the network-mean row subtracted from ``Y``: ``Y + mean_row`` are the weights of
    #: the absolute angles (frequencies are absolute, see :mod:`._functionals`).
    mean_row: np.ndarray | None = None


def state_space_modes(L, m: np.ndarray, d: np.ndarray) -> StateSpaceSystem:
    """Eigendecomposition of the linearised swing equations (paper ``eq:swinglin``).

    Dense non-symmetric eigensolver (LAPACK ``dgeev``) on ``N + n_inertial`` states:
    O((N + n_I)^3), about 10x a symmetric eigensolve of the same size. The inverse of
    the eigenvectors is that of ``dgeev``'s real basis (a conjugate pair as its real and
    imaginary parts), by :func:`_pair_inverse_rows`: a real inverse, a quarter of the
    flops and half the memory of the complex one.

    Parameters
    ----------
    L : ndarray or sparse, shape (N, N)
        Validated Laplacian, pu.
    m, d : ndarray, shape (N,)
        Inertia (pu s^2, ``m_i >= 0``) and damping (pu s, ``d_i > 0``).

    Returns
    -------
    StateSpaceSystem
    """
    n = m.size
    inertial = np.flatnonzero(m > 0)
    s = np.where(m > 0, m, d)
    A_L = L.toarray() if sp.issparse(L) else np.array(L, dtype=float)
    inv_sq = 1.0 / np.sqrt(s)
    L_hat = A_L * inv_sq[:, None] * inv_sq[None, :]
    n_i = inertial.size
    A = np.zeros((n + n_i, n + n_i))
    first = np.flatnonzero(m == 0)
    A[first, :n] = -L_hat[first]
    A[inertial, n + np.arange(n_i)] = 1.0
    A[n:, :n] = -L_hat[inertial]
    A[n + np.arange(n_i), n + np.arange(n_i)] = -d[inertial] / m[inertial]
    rho, W = _real_eig(A)
    zero = int(np.argmin(np.abs(rho)))
    rest = np.delete(np.arange(rho.size), zero)
    gap = np.min(np.abs(rho[rest]))
    if abs(rho[zero]) > 1e-6 * gap:
        raise ValueError(
            f"state-space system: no isolated zero eigenvalue (|rho| = {abs(rho[zero]):.3g}, "
            f"next {gap:.3g}); is the network connected?"
        )
    keep = rest[rho[rest].imag >= 0]
    vk = _pair_vectors(W[:n], rho, keep)  # (N, K) the kept eigenvectors' angle rows
    col_norm = _pair_norms(W, rho, keep, axis=0)  # |v_k|
    Winv = scipy.linalg.inv(W, overwrite_a=True, check_finite=False)
    del W
    # |row k of V^{-1}|: a pair's row is (W^{-1}[j] - i W^{-1}[j + 1]) / 2
    row_norm = _pair_norms(Winv, rho, keep, axis=1) * np.where(rho[keep].imag > 0, 0.5, 1.0)
    cond = float(np.max(col_norm * row_norm))
    if cond > CONDITION_WARN:
        logger.warning(
            "state-space eigenvectors are ill-conditioned (%.2g): expect relative "
            "errors ~ %.1g (near-critically damped modes)",
            cond,
            cond * 1e-16,
        )
    pair = np.where(rho[keep].imag > 0, 2.0, 1.0)
    Y = vk * inv_sq[:, None] * pair[None, :]
    mean_row = Y.mean(axis=0)
    Y = Y - mean_row  # angles relative to the network mean
    # input coordinate of node j: theta-row for first order, omega-row for inertial
    row = np.arange(n).copy()
    row[inertial] = n + np.arange(n_i)
    Vin = _pair_inverse_rows(Winv[:, row], rho, keep) * inv_sq[None, :]
    return StateSpaceSystem(rho=rho[keep], Y=Y, Vinv_input=Vin, condition=cond, mean_row=mean_row)


def _real_eig(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and ``dgeev``'s real eigenvector basis of a real matrix (overwritten).

    The calls of :func:`scipy.linalg.eig` (its workspace query, then ``dgeev``), so the
    same eigenpairs: a real eigenvalue's vector is its column of ``W``; for a conjugate
    pair ``rho_j``, ``rho_{j+1} = conj(rho_j)`` (``Im rho_j > 0``) the eigenvector of
    ``rho_j`` is ``W[:, j] + i W[:, j + 1]``.
    """
    lapack = scipy.linalg.lapack
    n = A.shape[0]
    lwork, info = lapack.dgeev_lwork(n, compute_vl=0, compute_vr=1)
    if info != 0:
        raise ValueError(f"dgeev workspace query failed (info {info})")
    wr, wi, _vl, W, info = lapack.dgeev(
        A, compute_vl=0, compute_vr=1, lwork=int(lwork.real), overwrite_a=1
    )
    if info != 0:
        raise ValueError(f"state-space eigensolver failed to converge (dgeev info {info})")
    return wr + 1j * wi, W


def _pair_vectors(W: np.ndarray, rho: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Columns ``keep`` of the complex eigenvectors, from rows of ``W`` (:func:`_real_eig`)."""
    out = W[:, keep].astype(complex)
    pair = rho[keep].imag > 0
    out[:, pair] += 1j * W[:, keep[pair] + 1]
    return out


def _pair_inverse_rows(Winv: np.ndarray, rho: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Rows ``keep`` of ``V^{-1}`` from (columns of) ``W^{-1}``.

    With ``v_j = a + i b`` and ``W = [.. a b ..]``, ``x = W alpha`` has
    ``c_j v_j + conj(c_j v_j)`` with ``alpha_j = 2 Re c_j``, ``alpha_{j+1} = -2 Im c_j``,
    so row j of ``V^{-1}`` is ``(W^{-1}[j] - i W^{-1}[j + 1]) / 2``; a real eigenvalue's
    row is its row of ``W^{-1}``.
    """
    out = Winv[keep].astype(complex)
    pair = rho[keep].imag > 0
    out[pair] = 0.5 * (Winv[keep[pair]] - 1j * Winv[keep[pair] + 1])
    return out


def _pair_norms(M: np.ndarray, rho: np.ndarray, keep: np.ndarray, axis: int) -> np.ndarray:
    """Euclidean norms of the columns (``axis=0``) or rows (1) ``keep`` of a real basis.

    A pair's norm is that of its two real vectors together (``|a + i b|``).
    """
    sq = np.sum(M * M, axis=axis)
    out = sq[keep].copy()
    pair = rho[keep].imag > 0
    out[pair] += sq[keep[pair] + 1]
    return np.sqrt(out)


def state_space_family(system: StateSpaceSystem, tau0: float, sources) -> StateSpaceModes:
    """Family for the general (inhomogeneous) case at correlation time ``tau0``.

    ``sources``: node indices (S,) or injection patterns (N, S), as for :func:`_modal_weights`.
    """
    r0 = 1.0 / tau0
    rho = system.rho
    sep = _separated(rho, -r0)
    denom = np.where(sep, rho + r0, 1.0)
    decay = -rho.real
    bound = np.where(sep, 1.0 / np.abs(denom), 1.0 / (np.e * np.minimum(decay, r0)))
    return StateSpaceModes(
        r0=r0,
        Y=system.Y,
        X=system.Vinv_input @ sources if sources.ndim == 2 else system.Vinv_input[:, sources],
        decay=np.where(sep, decay, np.minimum(decay, r0)),
        fastest=decay,
        frequency=np.abs(rho.imag),
        bound=bound,
        r0_residue=np.where(sep, -1.0 / denom, 0.0),
        special=~sep,
        rho=rho,
        condition=system.condition,
    )
