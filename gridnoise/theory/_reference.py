"""Angle references: what single-node angles are measured against.

Single-node angle statistics depend on the reference; frequencies and line flows do not.
"""

from __future__ import annotations

import enum

import numpy as np

__all__ = ["AngleReference", "reference_weights"]


class AngleReference(enum.StrEnum):
    """What single-node angles are measured against."""

    MEAN = "mean"  #: the plain network mean (today's default)
    INERTIA = "inertia"  #: the centre of inertia: weights m, or d where sum m = 0


def reference_weights(m, d, reference: AngleReference | str = AngleReference.MEAN):
    """Node weights ``w`` (summing to 1) of an angle reference ``sum_i w_i theta_i``.

    Parameters
    ----------
    m, d : ndarray, shape (N,)
        Inertia (pu s^2) and damping (pu s).
    reference : AngleReference or {'mean', 'inertia'}
        ``mean``: ``None`` (the plain mean, handled as before); ``inertia``: ``m / sum m``,
        or ``d / sum d`` where every ``m_i = 0`` (the first-order grid's centre of damping,
        which is its uniformly rotating coordinate).

    Returns
    -------
    ndarray, shape (N,), or None
        ``None`` for the plain mean.

    Raises
    ------
    ValueError
        For an unknown reference (the message lists the choices).
    """
    try:
        reference = AngleReference(reference)
    except ValueError:
        choices = ", ".join(r.value for r in AngleReference)
        raise ValueError(f"angle_reference: {reference!r} is not one of {choices}") from None
    if reference is AngleReference.MEAN:
        return None
    m = np.asarray(m, dtype=float)
    w = m if m.sum() > 0 else np.asarray(d, dtype=float)
    return w / w.sum()
