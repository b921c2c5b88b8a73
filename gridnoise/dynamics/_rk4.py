"""Classical fourth-order Runge–Kutta, fixed step, noise held over each step.

One step of h for y' = f(y) + b_k, with b_k the held step average of δP:
k1 = f(y), k2 = f(y + h/2 k1), k3 = f(y + h/2 k2), k4 = f(y + h k3),
y ← y + h/6 (k1 + 2k2 + 2k3 + k4). The stages are fused node by node in place
(buffers: stage state, accumulated increments, line forces), each realisation chunk
runs all the block's steps while its columns stay in cache.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from ._kernels import (
    accumulate_sample,
    line_forces,
    record_rows,
    sample_slot,
    subtract_noise,
)
from ._observables import sample_observables

__all__: list[str] = []


@kernel
def _stage_first(
    h2,
    d,
    w,
    ds,
    ws,
    acc_d,
    acc_w,
    force,
    p_base,
    damp,
    minv,
    dinv,
    order2,
    u0,
    u1,
    mbar,
    moments,
    sample,
    first,
):
    """First stage of a step, optionally adding the previous step's sample.

    With ``sample``, x = d − mbar (mbar from :func:`_stage_last`) is added to
    ``moments`` row by row while d[i] is in cache: the operations of
    :func:`~gridnoise.dynamics._kernels.accumulate_sample`, the same bits.
    """
    c = moments[0]
    s1 = moments[1]
    s2 = moments[2]
    s3 = moments[3]
    s4 = moments[4]
    for i in range(d.shape[0]):
        if sample:
            if first:
                for r in range(u0, u1):
                    c[i, r] = d[i, r] - mbar[r]
            for r in range(u0, u1):
                dd = (d[i, r] - mbar[r]) - c[i, r]
                d2 = dd * dd
                s1[i, r] += dd
                s2[i, r] += d2
                s3[i, r] += d2 * dd
                s4[i, r] += d2 * d2
        pb = p_base[i]
        if order2[i]:
            di = damp[i]
            mi = minv[i]
            for r in range(u0, u1):
                kd = w[i, r]
                kw = (pb - force[i, r] - di * kd) * mi
                force[i, r] = 0.0
                acc_d[i, r] = kd
                acc_w[i, r] = kw
                ds[i, r] = d[i, r] + h2 * kd
                ws[i, r] = kd + h2 * kw
        else:
            di = dinv[i]
            for r in range(u0, u1):
                kd = (pb - force[i, r]) * di
                force[i, r] = 0.0
                acc_d[i, r] = kd
                ds[i, r] = d[i, r] + h2 * kd


@kernel
def _stage_middle(c, d, w, ds, ws, acc_d, acc_w, force, p_base, damp, minv, dinv, order2, u0, u1):
    for i in range(d.shape[0]):
        pb = p_base[i]
        if order2[i]:
            di = damp[i]
            mi = minv[i]
            for r in range(u0, u1):
                kd = ws[i, r]
                kw = (pb - force[i, r] - di * kd) * mi
                force[i, r] = 0.0
                acc_d[i, r] += 2.0 * kd
                acc_w[i, r] += 2.0 * kw
                ds[i, r] = d[i, r] + c * kd
                ws[i, r] = w[i, r] + c * kw
        else:
            di = dinv[i]
            for r in range(u0, u1):
                kd = (pb - force[i, r]) * di
                force[i, r] = 0.0
                acc_d[i, r] += 2.0 * kd
                ds[i, r] = d[i, r] + c * kd


@kernel
def _stage_last(
    h6,
    d,
    w,
    ws,
    acc_d,
    acc_w,
    force,
    p_base,
    damp,
    minv,
    dinv,
    order2,
    u0,
    u1,
    mbar,
    mean,
    weights,
):
    """Last stage: complete the step, optionally with the network mean of the new state.

    With ``mean``, mbar[r] = mean_i d[i, r], summed in the order of
    :func:`~gridnoise.dynamics._kernels.network_mean` (the same bits, one pass less), or
    Σ_i w_i d[i, r] with non-empty ``weights`` (:func:`~gridnoise.dynamics._reference.
    weighted_mean`).
    """
    weighted = weights.shape[0] > 0
    if mean:
        for r in range(u0, u1):
            mbar[r] = 0.0
    for i in range(d.shape[0]):
        pb = p_base[i]
        if order2[i]:
            di = damp[i]
            mi = minv[i]
            for r in range(u0, u1):
                kd = ws[i, r]
                kw = (pb - force[i, r] - di * kd) * mi
                force[i, r] = 0.0
                d[i, r] += h6 * (acc_d[i, r] + kd)
                w[i, r] += h6 * (acc_w[i, r] + kw)
        else:
            di = dinv[i]
            for r in range(u0, u1):
                kd = (pb - force[i, r]) * di
                force[i, r] = 0.0
                d[i, r] += h6 * (acc_d[i, r] + kd)
        if mean and weighted:
            wi = weights[i]
            for r in range(u0, u1):
                mbar[r] += wi * d[i, r]
        elif mean:
            for r in range(u0, u1):
                mbar[r] += d[i, r]
    if mean and not weighted:
        inv = 1.0 / d.shape[0]
        for r in range(u0, u1):
            mbar[r] *= inv


@kernel(nogil=True)
def rk4_block(
    d, w, h, n_steps, step0, graph, nodes, src, noise, sampling, buf, moments, columns, work, obs
):
    """Advance ``n_steps`` RK4 steps of ``h`` (s) in place; sample after each step.

    Parameters
    ----------
    d, w : ndarray (N, R)
        Angle deviations δ (rad) and frequencies ω = δ̇ (rad/s; rows of first-order
        nodes unused).
    graph : tuple
        ``(heads, tails, weight, delta0, linear)``.
    nodes : tuple
        ``(p_base, damp, minv, dinv, order2)``.
    src, noise : ndarray
        Source node indices (M,) and held step averages δP (n_steps, M, R) (pu).
    sampling : tuple
        ``(burn_steps, sample_every, slot0, store, rows)``: a sample is taken after
        each step whose count exceeds ``burn_steps`` by a multiple of ``sample_every``;
        ``slot0`` is the index of the block's first sample; ``store`` (0 or 1): also
        write the samples at the kernel rows ``rows`` (int64, the observation nodes)
        to ``buf``.
    buf : ndarray (n_slots, len(rows), R)
        Receives the block's samples x_i = δ_i − mean_j δ_j (rad) at ``rows`` if
        ``store``.
    moments : ndarray (5, N, R)
        Centre and running sums of the current batch, updated by every sample
        (:func:`~gridnoise.dynamics._kernels.accumulate_sample`; a step's sample is
        added in the next step's first stage, the block's last one before return).
    columns : tuple
        ``(chunk, col0, col1)``: advance columns col0:col1 (the realisations of this
        call; threads take disjoint ranges), ``chunk`` of them at a time through all
        the steps (the cache block). A column's bits depend on neither.
    work : tuple
        Buffers ``(ds, ws, acc_d, acc_w, force, mbar)``.
    obs : tuple
        Frequency and flow statistics of every sample
        (:func:`~gridnoise.dynamics._observables.sample_observables`), skipped when
        both of its flags are off; ``obs[7]``: angle reference weights (N,) or empty
        for the plain network mean.

    Returns
    -------
    int
        −1, or the number of completed steps after which a line lost synchrony.
    """
    heads, tails, weight, delta0, linear = graph
    p_base, damp, minv, dinv, order2 = nodes
    burn_steps, sample_every, slot0, store, rows = sampling
    ds, ws, acc_d, acc_w, force, mbar = work
    chunk, col0, col1 = columns
    observing = obs[0][0] != 0 or obs[0][1] != 0
    weights = obs[7]  # angle reference weights (empty: the plain network mean)
    h2 = 0.5 * h
    h6 = h / 6.0
    for r0 in range(col0, col1, chunk):
        # unsigned column bounds: numba then emits no negative-index wraparound, and
        # LLVM vectorises the loops over realisations
        u0 = np.uint64(r0)
        u1 = np.uint64(min(r0 + chunk, col1))
        pending = False
        pending_first = False
        bad = 0  # lines out of synchrony at the state, found by sample_observables
        reuse = False  # force holds the line sums of d (from sample_observables)
        for k in range(n_steps):
            if not reuse:
                bad = line_forces(
                    d, u0, u1, heads, tails, weight, delta0, linear, force, True, k == 0
                )
            if bad:
                return step0 + k
            reuse = False
            subtract_noise(force, src, noise[k], u0, u1)
            _stage_first(
                h2,
                d,
                w,
                ds,
                ws,
                acc_d,
                acc_w,
                force,
                p_base,
                damp,
                minv,
                dinv,
                order2,
                u0,
                u1,
                mbar,
                moments,
                pending,
                pending_first,
            )
            pending = False
            for c in (h2, h):
                line_forces(ds, u0, u1, heads, tails, weight, delta0, linear, force, False, False)
                subtract_noise(force, src, noise[k], u0, u1)
                _stage_middle(
                    c, d, w, ds, ws, acc_d, acc_w, force, p_base, damp, minv, dinv, order2, u0, u1
                )
            line_forces(ds, u0, u1, heads, tails, weight, delta0, linear, force, False, False)
            subtract_noise(force, src, noise[k], u0, u1)
            slot = sample_slot(step0 + k + 1, burn_steps, sample_every)
            _stage_last(
                h6,
                d,
                w,
                ws,
                acc_d,
                acc_w,
                force,
                p_base,
                damp,
                minv,
                dinv,
                order2,
                u0,
                u1,
                mbar,
                slot >= 0,
                weights,
            )
            if slot >= 0:
                # added to the moments in the next step's first stage (or below)
                pending = True
                pending_first = slot == 0
                if store:
                    record_rows(d, u0, u1, mbar, rows, buf, slot - slot0)
                if observing:  # force is zero here; the next step reuses its line sums
                    bad = sample_observables(
                        d, w, noise[k], src, u0, u1, graph, obs, force, slot == 0
                    )
                    reuse = True
        if pending:
            accumulate_sample(d, u0, u1, mbar, moments, pending_first)
        if line_forces(d, u0, u1, heads, tails, weight, delta0, linear, force, True, True):
            return step0 + n_steps
    return -1
