"""The string choices shared by the config and the numerics, as one enum each.

A config value becomes a member here once, where the config is validated
(:mod:`gridnoise.config`); the numerics compare members, never strings. The module
imports nothing but :mod:`enum`, so reading a config loads no numba kernels and no grid
reader (``gridnoise grids`` stays fast).

- :class:`Scheme` — the time-stepping scheme (``gridnoise.dynamics.Scheme``);
- :class:`Dynamics` — nonlinear or linearised swing equations (``gridnoise.dynamics.Dynamics``);
- :class:`KronMode` — which buses a Kron reduction eliminates (``gridnoise.grids.KronMode``).

Examples
--------
>>> Scheme.from_config("stiff")
<Scheme.ROS34PW2: 'ros34pw2'>
>>> Scheme.ROS34PW2.config_name
'stiff'
"""

from __future__ import annotations

import enum
from typing import TypeVar

__all__ = ["Dynamics", "KronMode", "Scheme"]

_E = TypeVar("_E", bound=enum.Enum)


def _member(cls: type[_E], value: object, what: str) -> _E:
    try:
        return cls(value)
    except ValueError:
        raise ValueError(f"{what} must be one of {[m.value for m in cls]}, got {value!r}") from None


class Scheme(enum.StrEnum):
    """Time-stepping schemes: ``rk4`` (explicit), ``ros34pw2`` (stiff), ``auto``.

    A config spells ROS34PW2 ``stiff`` (:attr:`config_name`, :meth:`from_config`).
    """

    AUTO = "auto"
    RK4 = "rk4"
    ROS34PW2 = "ros34pw2"

    @classmethod
    def parse(cls, value: str | Scheme) -> Scheme:
        """The member for ``value``; ValueError listing the choices otherwise."""
        return _member(cls, value, "scheme")

    @property
    def config_name(self) -> str:
        """The config's spelling: ``auto``, ``rk4`` or ``stiff``."""
        return "stiff" if self is Scheme.ROS34PW2 else self.value

    @classmethod
    def from_config(cls, value: object) -> Scheme:
        """The member a config's spelling names; ValueError listing the spellings otherwise."""
        if isinstance(value, cls):
            return value
        for member in cls:
            if value == member.config_name:
                return member
        names = [m.config_name for m in cls]
        raise ValueError(f"Input should be {', '.join(map(repr, names[:-1]))} or {names[-1]!r}")


class Dynamics(enum.StrEnum):
    """``nonlinear`` (`eq:generators`) or ``linear`` (`eq:swinglin`)."""

    NONLINEAR = "nonlinear"
    LINEAR = "linear"

    @classmethod
    def parse(cls, value: str | Dynamics) -> Dynamics:
        """The member for ``value``; ValueError listing the choices otherwise."""
        return _member(cls, value, "dynamics")


class KronMode(enum.StrEnum):
    """Which buses a Kron reduction eliminates."""

    NEGATIVE = "negative"  # zero-injection buses at the ends of negative-reactance branches
    ZERO_INJECTION = "zero_injection"  # every zero-injection bus
    GENERATORS = "generators"  # keep generator buses only (injections redistributed)
    NONE = "none"
