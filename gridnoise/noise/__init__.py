"""Feed-in noise processes δP(t): Ornstein–Uhlenbeck processes with non-Gaussian statistics.

- :class:`LevyNoise` — OU driven by a Lévy process; σ, a3, a4 of δP independent of dt.
- :class:`LognormalNoise` — the reference paper's discrete recursion (Supplement,
  `eq:noise`) with log-normal innovations; a3, a4 depend on dt.
- :class:`CommonFactorNoise` — correlated sources δP_s = √ρ C + √(1−ρ) I_s.

Both follow the :class:`NoiseProcess` interface used by the integrator;
:func:`noise_seed` is the root ``SeedSequence`` of a job's noise streams.
"""

from enum import StrEnum

from ._base import NoiseProcess
from ._correlated import CommonFactorNoise, component_scale
from ._levy import LevyNoise
from ._lognormal import LognormalNoise, xi_cumulants
from ._seeds import noise_seed

__all__ = [
    "CommonFactorNoise",
    "LevyNoise",
    "LognormalNoise",
    "NoiseKind",
    "NoiseProcess",
    "component_scale",
    "make_noise",
    "noise_seed",
    "xi_cumulants",
]


class NoiseKind(StrEnum):
    """Names of the noise models, as written in configuration files."""

    LEVY = "levy"
    LOGNORMAL = "lognormal"


_CLASSES: dict[NoiseKind, type[NoiseProcess]] = {
    NoiseKind.LEVY: LevyNoise,
    NoiseKind.LOGNORMAL: LognormalNoise,
}


def make_noise(kind: str | NoiseKind, **parameters: float) -> NoiseProcess:
    """Build a noise process from its kind and its keyword parameters.

    Parameters
    ----------
    kind : str or NoiseKind
        ``"levy"`` or ``"lognormal"``.
    **parameters : float
        The fields of the class (see :class:`LevyNoise`, :class:`LognormalNoise`).

    Raises
    ------
    ValueError
        For an unknown kind (the message lists the choices) or an invalid parameter.

    Examples
    --------
    >>> make_noise("levy", sigma=0.1, skewness=0.0, kurtosis=0.0, tau0=1.0).jump_rate
    0.0
    """
    try:
        kind = NoiseKind(kind)
    except ValueError:
        choices = ", ".join(k.value for k in NoiseKind)
        raise ValueError(f"noise kind must be one of {choices}, got {kind!r}") from None
    return _CLASSES[kind](**parameters)
