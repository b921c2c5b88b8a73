"""Weighted angle references of the ensemble kernels (``angle_reference: inertia``).

The default reference is the plain network mean (:func:`~gridnoise.dynamics._kernels.
network_mean`, unchanged); with node weights w (Σ w = 1, e.g. the centre of inertia
m/Σm) the sampled deviations are x_i = δ_i − Σ_j w_j δ_j.
"""

from __future__ import annotations

from ._jit import kernel

__all__: list[str] = []


@kernel
def weighted_mean(state, r0, r1, weights, out):
    """out[r] = Σ_i w_i state[i, r] (fixed summation order over nodes)."""
    for r in range(r0, r1):
        out[r] = 0.0
    for i in range(state.shape[0]):
        wi = weights[i]
        for r in range(r0, r1):
            out[r] += wi * state[i, r]
