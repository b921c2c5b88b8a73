"""Linearly implicit Rosenbrock-W scheme ROS34PW2 for stiff grids, one sparse LU per job.

Real grids are stiff: a first-order load bus relaxes at λ/d ~ 10⁵ s⁻¹, far faster than
the 0.1–100 s of interest. ROS34PW2 (Rang & Angermann 2005, BIT 45:761) is a 4-stage
Rosenbrock-W method of order 3, L-stable and stiffly accurate, whose order holds for
any approximation W of the Jacobian. Its Jacobian is frozen at the operating point,

    J = ∂f/∂(δ, ω) at θ⁰:  δ̇_g = ω_g,  m ω̇_g = −d ω_g − (L δ)_g,  d δ̇_l = −(L δ)_l,

(exact for ``dynamics="linear"``, an O(δ) approximation for the nonlinear equations).
In the transformed variables u_i = Σ_j Γ_ij k_j (Hairer & Wanner IV, eq. 7.25) a stage is

    (I/(hγ) − J) u_i = f(y + Σ_j a_ij u_j) + Σ_j (c_ij / h) u_j,   y ← y + Σ_j m_j u_j,

and eliminating ω_g reduces the (N + N_g)-system to one symmetric N × N system,

    (L + diag(c)) u_δ = m r_ω + (m/(hγ) + d) r_δ,   c_i = m_i/(hγ)² + d_i/(hγ),
    u_ω = u_δ/(hγ) − r_δ   (second-order nodes),

the same formula with m_i = 0 on first-order nodes. ``L + diag(c)`` is factorised once
(``scipy.sparse.linalg.splu``, minimum degree) and its triangular factors are applied by
a compiled kernel to all R realisations at once (realisations innermost).

The kernel's rows are the factor's pivot order (:func:`factor_order`), so the factor
needs no permutation: a stage's right-hand side is written straight into the stage's
u_δ and solved there in place (:func:`_solve`), with no copies into and out of the
factor's order. A stage s ≥ 1 computes its state and its right-hand side but the line
flows in one pass (:func:`_stage_prepare`, each sum in registers); the line forces then
add the flows straight into that right-hand side. The first stage's state is y itself;
its line sums go through a buffer of their own, which the observables fill too. The
step needs no pass over the four stages: ROS34PW2 is stiffly accurate, so y ← z₄ + u₄
(:func:`_finish`).

The held noise makes each step an autonomous problem, so the deterministic order (3)
applies to the piecewise-constant forcing; the hold itself costs O(h²) in the
stationary variance (see :mod:`gridnoise.dynamics._simulate`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._jit import kernel
from ._kernels import (
    accumulate_sample,
    line_forces,
    network_mean,
    record_rows,
    sample_slot,
    subtract_noise,
)
from ._observables import sample_observables
from ._reference import weighted_mean
from ._system import SwingSystem

logger = logging.getLogger(__name__)

__all__: list[str] = []

# ROS34PW2 (Rang & Angermann 2005): γ, α (strictly lower), Γ (strictly lower), b.
ROS34PW2_GAMMA = 0.435866521508459
_ALPHA = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [0.87173304301691801, 0.0, 0.0, 0.0],
        [0.84457060015369423, -0.11299064236484185, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
_GAMMA_OFF = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [-0.87173304301691801, 0.0, 0.0, 0.0],
        [-0.90338057013044082, 0.054180672388095326, 0.0, 0.0],
        [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, 0.0],
    ]
)
_B = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.435866521508459])


def ros34pw2_transformed() -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Coefficients (a, c, m, γ) of ROS34PW2 in the variables u = Γ k (HW IV 7.25)."""
    gamma = ROS34PW2_GAMMA
    big_gamma = _GAMMA_OFF + gamma * np.eye(4)
    inv = np.linalg.inv(big_gamma)
    a = _ALPHA @ inv
    c = np.diag(np.diag(inv)) - inv
    m = _B @ inv
    return np.ascontiguousarray(a), np.ascontiguousarray(c), np.ascontiguousarray(m), gamma


@dataclass(frozen=True, eq=False)
class ReducedFactor:
    """Sparse LU of K = L + diag(c) as flat arrays.

    ``Pr K Pc = L U`` with ``L`` unit lower; ``lower``/``upper`` hold the strictly
    triangular parts in CSC, ``upper_inv_diag`` the reciprocal of U's diagonal.
    """

    perm_r: np.ndarray
    perm_c: np.ndarray
    lower: tuple[np.ndarray, np.ndarray, np.ndarray]
    upper: tuple[np.ndarray, np.ndarray, np.ndarray]
    upper_inv_diag: np.ndarray
    nnz: int

    @property
    def natural(self) -> bool:
        """Whether both permutations are the identity (K is L U as it stands)."""
        ident = np.arange(len(self.perm_r))
        return bool(np.array_equal(self.perm_r, ident) and np.array_equal(self.perm_c, ident))

    def solve_arrays(self) -> tuple:
        """``factor`` of :func:`ros_block` and the arguments of :func:`_solve` after x.

        ``(lp, li, lx, up, ui, ux, uinv)``: the strict lower and upper parts (CSC) and
        1/diag(U). Only for a :attr:`natural` factor: the solves apply no permutation.
        """
        if not self.natural:
            raise ValueError("the factor has permutations; factorise in factor_order()")
        return (*self.lower, *self.upper, self.upper_inv_diag)


def factorise(
    system: SwingSystem, dt: float, gamma: float = ROS34PW2_GAMMA, *, natural: bool = False
) -> ReducedFactor:
    """Factorise K = L + diag(m/(hγ)² + d/(hγ)) once for step ``dt`` (s).

    The columns are ordered by minimum degree on K's graph, or, with ``natural``, kept
    as they are (for a system already in :func:`factor_order`: the same factor, with
    no permutation). Pivots stay on the diagonal (K is symmetric positive definite),
    so ``perm_r`` equals ``perm_c``.
    """
    hg = dt * gamma
    diag = system.inertia / hg**2 + system.damping / hg
    k = (system.laplacian + sp.diags(diag)).tocsc()
    lu = spla.splu(
        k,
        permc_spec="NATURAL" if natural else "MMD_AT_PLUS_A",
        diag_pivot_thresh=0.0,
        options={"SymmetricMode": True},
    )
    lower = _strict(lu.L.tocsc(), below=True)
    upper_csc = lu.U.tocsc()
    upper = _strict(upper_csc, below=False)
    udiag = upper_csc.diagonal()
    logger.debug("factorised K (N=%d): nnz(L)=%d nnz(U)=%d", k.shape[0], lu.L.nnz, lu.U.nnz)
    return ReducedFactor(
        perm_r=np.ascontiguousarray(lu.perm_r, dtype=np.int64),
        perm_c=np.ascontiguousarray(lu.perm_c, dtype=np.int64),
        lower=lower,
        upper=upper,
        upper_inv_diag=1.0 / udiag,
        nnz=int(lu.L.nnz + lu.U.nnz),
    )


def factor_order(system: SwingSystem, dt: float) -> np.ndarray:
    """Node order (new position → old index) of K's factorisation: its pivot order.

    A system permuted into this order (:func:`~gridnoise.dynamics._system.permuted`)
    factorises with no permutation and the same fill (``factorise(..., natural=True)``):
    its rows are the factor's, so the solves of :func:`ros_block` run in place on the
    kernel's arrays.
    """
    factor = factorise(system, dt)
    if not np.array_equal(factor.perm_r, factor.perm_c):
        raise RuntimeError("SuperLU pivoted off the diagonal of K (symmetric positive definite)")
    return np.argsort(factor.perm_r).astype(np.int64)


def _strict(mat: sp.csc_matrix, *, below: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    coo = mat.tocoo()
    keep = coo.row > coo.col if below else coo.row < coo.col
    strict = sp.csc_matrix((coo.data[keep], (coo.row[keep], coo.col[keep])), shape=mat.shape)
    strict.sort_indices()
    return (
        strict.indptr.astype(np.int64),
        strict.indices.astype(np.int64),
        strict.data.astype(np.float64),
    )


@kernel
def _first_rhs(hg, w, uw0, rhs, force, p_base, inertia, damp, order2, r0, r1):
    """The first stage's rhs = m r_ω + (m/(hγ) + d) r_δ, from the line sums in ``force``.

    ``force`` holds the line sums of y (computed here, or left there by the observables)
    less the noise at the sources; ``uw0`` (uw[0]) keeps r_δ = ω on second-order nodes.
    :func:`ros_block` passes ``ud[0]`` as ``rhs``, solved there in place.
    """
    for i in range(w.shape[0]):
        pb = p_base[i]
        di = damp[i]
        if order2[i]:
            coef = inertia[i] / hg + di
            for r in range(r0, r1):
                x = w[i, r]
                uw0[i, r] = x
                rhs[i, r] = ((pb - force[i, r]) - di * x) + coef * x
        else:
            for r in range(r0, r1):
                rhs[i, r] = pb - force[i, r]


@kernel
def _stage_prepare(
    s, h, hg, d, w, zd, zw, ud, uw, rhs, rs, a, c, p_base, inertia, damp, order2, r0, r1
):
    """Stage s ≥ 1 in one pass: its state (zd, zw) and its right-hand side but the lines.

    zd = d + Σ_j a_sj u_δj (zw likewise); ``rhs`` gets m r_ω + (m/(hγ) + d) r_δ without
    the line flows, which :func:`~gridnoise.dynamics._kernels.line_forces` then adds
    into it (with the weights negated); ``rs`` = uw[s] keeps r_δ on second-order nodes.
    Each element's sums run in registers, each u_j read once: one loop per stage
    (s = 1, 2, 3) and kind of node, every sum taken in the order j = 0, 1, 2.
    :func:`ros_block` passes ``ud[s]`` and ``uw[s]`` as ``rhs`` and ``rs``; ``ud`` and
    ``uw`` are read at j < s only (:mod:`._jit`'s promise).
    """
    a0, a1, a2 = a[s, 0], a[s, 1], a[s, 2]
    c0, c1, c2 = c[s, 0] / h, c[s, 1] / h, c[s, 2] / h
    for i in range(d.shape[0]):
        pb = p_base[i]
        di = damp[i]
        if order2[i]:
            mi = inertia[i]
            m0, m1, m2 = mi * c0, mi * c1, mi * c2
            coef = mi / hg + di
            if s == 1:
                for r in range(r0, r1):
                    v0, q0 = ud[0, i, r], uw[0, i, r]
                    zd[i, r] = d[i, r] + a0 * v0
                    z = w[i, r] + a0 * q0
                    zw[i, r] = z
                    x = z + c0 * v0
                    rs[i, r] = x
                    rhs[i, r] = ((pb - di * z) + m0 * q0) + coef * x
            elif s == 2:
                for r in range(r0, r1):
                    v0, q0 = ud[0, i, r], uw[0, i, r]
                    v1, q1 = ud[1, i, r], uw[1, i, r]
                    zd[i, r] = (d[i, r] + a0 * v0) + a1 * v1
                    z = (w[i, r] + a0 * q0) + a1 * q1
                    zw[i, r] = z
                    x = (z + c0 * v0) + c1 * v1
                    rs[i, r] = x
                    rhs[i, r] = (((pb - di * z) + m0 * q0) + m1 * q1) + coef * x
            else:
                for r in range(r0, r1):
                    v0, q0 = ud[0, i, r], uw[0, i, r]
                    v1, q1 = ud[1, i, r], uw[1, i, r]
                    v2, q2 = ud[2, i, r], uw[2, i, r]
                    zd[i, r] = ((d[i, r] + a0 * v0) + a1 * v1) + a2 * v2
                    z = ((w[i, r] + a0 * q0) + a1 * q1) + a2 * q2
                    zw[i, r] = z
                    x = ((z + c0 * v0) + c1 * v1) + c2 * v2
                    rs[i, r] = x
                    rhs[i, r] = ((((pb - di * z) + m0 * q0) + m1 * q1) + m2 * q2) + coef * x
        else:
            k0, k1, k2 = di * c0, di * c1, di * c2
            if s == 1:
                for r in range(r0, r1):
                    v0 = ud[0, i, r]
                    zd[i, r] = d[i, r] + a0 * v0
                    rhs[i, r] = pb + k0 * v0
            elif s == 2:
                for r in range(r0, r1):
                    v0, v1 = ud[0, i, r], ud[1, i, r]
                    zd[i, r] = (d[i, r] + a0 * v0) + a1 * v1
                    rhs[i, r] = (pb + k0 * v0) + k1 * v1
            else:
                for r in range(r0, r1):
                    v0, v1, v2 = ud[0, i, r], ud[1, i, r], ud[2, i, r]
                    zd[i, r] = ((d[i, r] + a0 * v0) + a1 * v1) + a2 * v2
                    rhs[i, r] = ((pb + k0 * v0) + k1 * v1) + k2 * v2


@kernel
def _stage_omega(s, hg, ud, uw, order2, r0, r1):
    inv = 1.0 / hg
    for i in range(order2.shape[0]):
        if order2[i]:
            for r in range(r0, r1):
                uw[s, i, r] = ud[s, i, r] * inv - uw[s, i, r]


@kernel
def _finish(hg, d, w, zd, zw, u, r_delta, order2, r0, r1):
    """The step from the last stage: y ← z₄ + u₄ (ROS34PW2 is stiffly accurate).

    Its m equals the last row of a with 1 on the diagonal (m_j = a_4j for j < 4,
    m_4 = 1; to rounding in :func:`ros34pw2_transformed`), so y + Σ_j m_j u_j is the
    last stage's state plus its u. ``u`` is ud[3]; ``r_delta`` is uw[3] before its
    ω update, u_ω = u_δ/(hγ) − r_δ, which is folded in here.
    """
    inv = 1.0 / hg
    for i in range(d.shape[0]):
        for r in range(r0, r1):
            d[i, r] = zd[i, r] + u[i, r]
        if order2[i]:
            for r in range(r0, r1):
                w[i, r] = zw[i, r] + (u[i, r] * inv - r_delta[i, r])


@kernel
def _solve(x, r0, r1, lp, li, lx, up, ui, ux, uinv):
    """x[:, r0:r1] ← K⁻¹ x[:, r0:r1] in place, for K = L U with no permutation.

    Column-oriented substitutions: L's strict part (``lp, li, lx``, CSC) forward, then
    U's (``up, ui, ux``, CSC) backward with the reciprocal diagonal ``uinv``.
    """
    n = x.shape[0]
    for j in range(n):
        for p in range(lp[j], lp[j + 1]):
            i = li[p]
            v = lx[p]
            for r in range(r0, r1):
                x[i, r] -= v * x[j, r]
    for j in range(n - 1, -1, -1):
        dj = uinv[j]
        for r in range(r0, r1):
            x[j, r] *= dj
        for p in range(up[j], up[j + 1]):
            i = ui[p]
            v = ux[p]
            for r in range(r0, r1):
                x[i, r] -= v * x[j, r]


@kernel(nogil=True)
def ros_block(
    d,
    w,
    h,
    n_steps,
    step0,
    graph,
    nodes,
    src,
    noise,
    sampling,
    buf,
    moments,
    columns,
    work,
    tableau,
    factor,
    obs,
):
    """Advance ``n_steps`` ROS34PW2 steps of ``h`` (s) in place; sample after each step.

    Same arguments as :func:`gridnoise.dynamics._rk4.rk4_block`, with
    ``nodes = (p_base, damp, inertia, order2, minus)`` (``minus``: the line weights
    negated, so that :func:`line_forces` subtracts the flows from a right-hand side),
    ``work = (zd, zw, ud, uw, force, mbar)`` (ud, uw of shape (4, N, R)),
    ``tableau = (a, c, γ)`` from :func:`ros34pw2_transformed` (its m is the last row of
    a, which :func:`_finish` uses), ``factor`` from :meth:`ReducedFactor.solve_arrays`
    (the rows in :func:`factor_order`) and ``obs`` as there.
    """
    heads, tails, weight, delta0, linear = graph
    p_base, damp, inertia, order2, minus = nodes
    burn_steps, sample_every, slot0, store, rows = sampling
    zd, zw, ud, uw, force, mbar = work
    a, c, gamma = tableau
    lp, li, lx, up, ui, ux, uinv = factor
    hg = h * gamma
    chunk, col0, col1 = columns
    observing = obs[0][0] != 0 or obs[0][1] != 0
    weights = obs[7]
    weighted = weights.shape[0] > 0
    for r0 in range(col0, col1, chunk):
        u0 = np.uint64(r0)
        u1 = np.uint64(min(r0 + chunk, col1))
        bad = 0  # lines out of synchrony at the state, found by sample_observables
        reuse = False  # force holds the line sums of d (from sample_observables)
        for k in range(n_steps):
            # the first stage: its state is y itself, its line sums go through force
            # (where the observables leave those of the sampled state)
            if not reuse:
                bad = line_forces(
                    d, u0, u1, heads, tails, weight, delta0, linear, force, True, True
                )
            reuse = False
            if bad:
                return step0 + k
            subtract_noise(force, src, noise[k], u0, u1)
            # the right-hand side straight into u_0, solved there (rows in pivot order)
            _first_rhs(hg, w, uw[0], ud[0], force, p_base, inertia, damp, order2, u0, u1)
            _solve(ud[0], u0, u1, lp, li, lx, up, ui, ux, uinv)
            _stage_omega(0, hg, ud, uw, order2, u0, u1)
            for s in range(1, 4):
                rhs = ud[s]
                _stage_prepare(
                    s, h, hg, d, w, zd, zw, ud, uw, rhs, uw[s], a, c, p_base, inertia, damp,
                    order2, u0, u1,
                )  # fmt: skip
                # the line flows straight into the right-hand side (weights negated)
                line_forces(zd, u0, u1, heads, tails, minus, delta0, linear, rhs, False, False)
                for q in range(src.shape[0]):
                    row = rhs[src[q]]
                    for r in range(u0, u1):
                        row[r] += noise[k, q, r]
                _solve(rhs, u0, u1, lp, li, lx, up, ui, ux, uinv)
                if s < 3:
                    _stage_omega(s, hg, ud, uw, order2, u0, u1)
            _finish(hg, d, w, zd, zw, ud[3], uw[3], order2, u0, u1)
            slot = sample_slot(step0 + k + 1, burn_steps, sample_every)
            if slot >= 0:
                if weighted:
                    weighted_mean(d, u0, u1, weights, mbar)
                else:
                    network_mean(d, u0, u1, mbar)
                accumulate_sample(d, u0, u1, mbar, moments, slot == 0)
                if store:
                    record_rows(d, u0, u1, mbar, rows, buf, slot - slot0)
                if observing:  # the next step reuses the line sums in force
                    for i in range(force.shape[0]):
                        for r in range(u0, u1):
                            force[i, r] = 0.0
                    bad = sample_observables(
                        d, w, noise[k], src, u0, u1, graph, obs, force, slot == 0
                    )
                    reuse = True
        if line_forces(d, u0, u1, heads, tails, weight, delta0, linear, force, True, True):
            return step0 + n_steps
    return -1
