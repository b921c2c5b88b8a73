"""Compiled (numba) kernels shared by the time-stepping schemes.

Layout: every state array is ``(N, R)``, C-contiguous, with the realisation axis
innermost, so that each node's or line's work is a contiguous, vectorisable loop over
realisations. Realisations never interact: the kernels process columns ``r0:r1`` in
chunks that fit the cache, and every column sees the same sequence of IEEE operations
(no fastmath, no FMA contraction, no reduction across realisations), so a column's bits
do not depend on R or on the chunking.

All kernels are single-threaded (a sweep runs one job per core).
"""

from __future__ import annotations

import math

import numba as nb

from ._jit import kernel

__all__: list[str] = []

HALF_PI = 1.5707963267948966
PI = 3.141592653589793

# sin(x)/x = p(x²) on |x| ≤ π/2: weighted least squares fit of degree 8 in x²
# (degree 17 in x); approximation error 2e-18, evaluation error ≈ 1 ulp.
_S1 = -0.16666666666666666
_S2 = 0.008333333333333224
_S3 = -0.00019841269841219342
_S4 = 2.7557319212772887e-06
_S5 = -2.5052107014983092e-08
_S6 = 1.6058946524929673e-10
_S7 = -7.643161454345807e-13
_S8 = 2.722894354433937e-15


@nb.njit(cache=True, inline="always")
def fast_sin(x):
    """sin(x) for |x| ≤ 3π/2, branch-free (vectorisable), |error| ≲ 3e-16.

    |x| > π/2 is reflected, sin(x) = sin(±π − x); the odd polynomial of degree 17 then
    runs on |y| ≤ π/2. Angles on a synchronous line stay within π/2 at every step end
    (checked), so stage values never leave the valid range in a stable run.

    The polynomial p(t) in t = y² is evaluated in Estrin's scheme (pairs, then pairs
    of pairs in t² and t⁴), whose dependency chain is 6 operations long against
    Horner's 14, for two operations more (16): a loop of sines ran 1.23x as fast (3.45
    against 2.81 G sines/s on an AMD EPYC, Zen 5, three one-off runs of each), so the
    shorter chain is what that loop waited on. Its rounding differs from Horner's in
    about 6 % of arguments, by 1 ulp: over 4 million arguments on ±3π/2 both are within
    2.2e-16 of ``numpy.sin``, and within 2 ulp of it on ±π/2.
    """
    y = x
    if abs(x) > HALF_PI:
        y = math.copysign(PI, x) - x
    t = y * y
    t2 = t * t
    t4 = t2 * t2
    low = (_S1 + _S2 * t) + (_S3 + _S4 * t) * t2
    high = (_S5 + _S6 * t) + (_S7 + _S8 * t) * t2
    return y + y * (t * (low + high * t4))


@kernel
def line_forces(state, r0, r1, heads, tails, weight, delta0, linear, force, check, zero):
    """Scatter the line flows into ``force[:, r0:r1]`` (pu); count bad lines if ``check``.

    Nonlinear: flow_e = B_e sin(Δ⁰_e + δ_i − δ_j) (`eq:generators`); linear:
    flow_e = B_e cos(Δ⁰_e) (δ_i − δ_j) (`eq:swinglin`, ``weight`` then holds the
    cos-weighted B). ``force_i = Σ_e ±flow_e``, added to ``force`` as it is unless
    ``zero`` (callers that consume and re-zero the forces row by row pass False). With
    ``check``, returns the number of
    (line, realisation) pairs with |Δ⁰ + δ_i − δ_j| > π/2 or NaN (loss of synchrony).
    """
    if zero:
        for i in range(state.shape[0]):
            for r in range(r0, r1):
                force[i, r] = 0.0
    bad = 0
    for e in range(heads.shape[0]):
        i = heads[e]
        j = tails[e]
        b = weight[e]
        d0 = delta0[e]
        if linear:
            for r in range(r0, r1):
                s = b * (state[i, r] - state[j, r])
                force[i, r] += s
                force[j, r] -= s
        elif not check:
            for r in range(r0, r1):
                s = b * fast_sin(d0 + (state[i, r] - state[j, r]))
                force[i, r] += s
                force[j, r] -= s
        else:
            for r in range(r0, r1):
                x = d0 + (state[i, r] - state[j, r])
                if not abs(x) <= HALF_PI:
                    bad += 1
                s = b * fast_sin(x)
                force[i, r] += s
                force[j, r] -= s
        if check and linear:
            for r in range(r0, r1):
                x = d0 + (state[i, r] - state[j, r])
                if not abs(x) <= HALF_PI:
                    bad += 1
    return bad


@kernel
def subtract_noise(force, src, noise_k, r0, r1):
    """force[src[q], r] −= δP[q, r] for the held noise of one step (pu)."""
    for q in range(src.shape[0]):
        i = src[q]
        for r in range(r0, r1):
            force[i, r] -= noise_k[q, r]


@kernel
def network_mean(state, r0, r1, out):
    """out[r] = mean_i state[i, r] (fixed summation order over nodes)."""
    n = state.shape[0]
    for r in range(r0, r1):
        out[r] = 0.0
    for i in range(n):
        for r in range(r0, r1):
            out[r] += state[i, r]
    inv = 1.0 / n
    for r in range(r0, r1):
        out[r] *= inv


@kernel
def record_rows(state, r0, r1, mbar, rows, buf, slot):
    """buf[slot, q, r] = x = δ_i − mbar[r] at node i = rows[q] (the observation nodes).

    ``mbar`` is the sample's angle reference, computed by the caller (the network mean
    of the last stage or :func:`network_mean`, or a weighted one); only the observed
    rows are written, since histograms and series use nothing else.
    """
    out = buf[slot]
    for q in range(rows.shape[0]):
        i = rows[q]
        for r in range(r0, r1):
            out[q, r] = state[i, r] - mbar[r]


@kernel
def accumulate_sample(state, r0, r1, mbar, moments, first):
    """Add the sample x_i = δ_i − mbar (mbar = mean_j δ_j, computed by the caller).

    ``moments`` (5, N, R) holds the centre c and the sums Σd, Σd², Σd³, Σd⁴ of
    d = x − c over the samples of the current batch (see
    :meth:`gridnoise.statistics.MomentAccumulator.from_sums`); with ``first`` the
    centre is set to this sample first (the first sample of a run). One pass over the
    state; no sample buffer.
    """
    c = moments[0]
    s1 = moments[1]
    s2 = moments[2]
    s3 = moments[3]
    s4 = moments[4]
    if first:
        for i in range(state.shape[0]):
            for r in range(r0, r1):
                c[i, r] = state[i, r] - mbar[r]
    for i in range(state.shape[0]):
        for r in range(r0, r1):
            dd = (state[i, r] - mbar[r]) - c[i, r]
            d2 = dd * dd
            s1[i, r] += dd
            s2[i, r] += d2
            s3[i, r] += d2 * dd
            s4[i, r] += d2 * d2


@kernel
def sample_slot(step_count, burn_steps, sample_every):
    """Index of the sample taken after ``step_count`` completed steps, or −1."""
    k = step_count - burn_steps
    if k <= 0 or k % sample_every != 0:
        return -1
    return k // sample_every - 1
