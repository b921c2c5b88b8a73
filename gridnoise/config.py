"""Sweep configuration: YAML in, a typed, frozen, validated :class:`SweepConfig` out.

The schema is documented by the annotated ``configs/quickstart.yaml``. Every mistake — an
unknown key, a wrong type, an out-of-range value — raises :class:`ConfigError` with a
one-line message naming the key; ``gridnoise run`` turns it into exit code 2 before
anything is written.
"""

from __future__ import annotations

import enum
import math
import os
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    PrivateAttr,
    StrictInt,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from gridnoise.inertia import (
    DEFAULT_DROOP,
    MACHINE_MAX,
    PROFILE_PARAMETERS,
    REQUIRED_PARAMETERS,
    InertiaProfile,
)
from gridnoise.options import Dynamics, KronMode, Scheme

__all__ = [
    "ConfigError",
    "SweepConfig",
    "GridConfig",
    "GRID_SOURCES",
    "InertiaConfig",
    "LevyNoiseConfig",
    "LognormalNoiseConfig",
    "SourcesConfig",
    "SimulationConfig",
    "DisturbanceConfig",
    "TheoryConfig",
    "ReportConfig",
    "LimitsConfig",
    "ThresholdsConfig",
    "Observable",
    "AngleReference",
    "Placement",
    "load_config",
    "parse_config",
    "read_mapping",
    "read_value",
    "load_yaml",
    "RefusedYAML",
    "read_config_text",
    "parse_inertia_label",
    "TAU0_RANGE",
    "SIGMA_MAX",
    "MAX_JUMPS_PER_STEP",
]


class ConfigError(ValueError):
    """An invalid sweep configuration (one line, naming the key)."""


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def _not_a_boolean(value):
    """YAML's ``true``/``false`` are not the numbers 1 and 0 (plain pydantic reads them so)."""
    if isinstance(value, bool):
        raise ValueError(f"Input should be a number, not the boolean {str(value).lower()}")
    return value


#: Refuses ``true`` and ``false`` where a number is expected; last in an ``Annotated`` (after
#: the ``Field`` constraints, which pydantic then checks in their usual order).
_NOT_BOOL = BeforeValidator(_not_a_boolean)
#: A real number: a float or an int (``sigma: 1``), or a string ``float()`` reads (YAML 1.1
#: reads ``1e-3`` as a string); ``true`` and ``false`` are refused, not read as 1 and 0.
Number = Annotated[float, _NOT_BOOL]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False), _NOT_BOOL]
#: An integer that YAML wrote as one: ``true`` and ``7.0`` are refused, not read as 1 and 7.
Integer = StrictInt
#: Largest seed: 128 bits, the entropy of ``numpy.random.SeedSequence()``.
SEED_MAX = 2**128 - 1

#: Correlation times τ0 (s) the numerics are checked over (the theory at σ = 1000 pu,
#: a4 = 1000 on case118 from 1e-12 to 1e12 s; a simulation's τ0 is bounded further by
#: MAX_JUMPS_PER_STEP). Far outside, c_p = p κ_p/τ0 overflows (τ0 = 1e-300).
TAU0_RANGE = (1e-9, 1e9)
#: Largest noise standard deviation σ (pu): far beyond any physical feed-in fluctuation
#: (a few pu already desynchronises a grid), and σ⁴ c_p stay finite.
SIGMA_MAX = 1e3
#: Largest expected number of jumps per time step and source of the Lévy sampler,
#: dt/(a4 τ0): memory and time per step grow with it (5000 jumps: 3.5 GB for one small job).
MAX_JUMPS_PER_STEP = 100.0
#: Relative tolerance of "a whole number of time steps" (as the integrator's).
_STEP_TOL = 1e-6


#: A scheme as a config spells it (``auto | rk4 | stiff``), read into the one
#: :class:`gridnoise.options.Scheme` (``stiff`` is ROS34PW2) and written back as spelt.
SchemeSetting = Annotated[
    Scheme,
    BeforeValidator(Scheme.from_config),
    PlainSerializer(lambda s: s.config_name, return_type=str),
]


class Candidates(enum.StrEnum):
    all = "all"
    generators = "generators"
    loads = "loads"
    renewables = "renewables"  # buses with renewable feed-in (``Grid.is_renewable``)


class Placement(enum.StrEnum):
    """``sources.placement``: how a random placement picks its buses."""

    uniform = "uniform"  # any n_sources distinct candidates
    clustered = "clustered"  # n_sources candidates within `radius` hops of a random centre


#: The keys of ``grid:`` that name where a grid comes from, and what each holds.
GRID_SOURCES = {
    "case": "a shipped grid",
    "file": "a MATPOWER .m file",
    "pandapower": "a pandapower JSON net",
    "pypsa": "a PyPSA netCDF network",
}


def _resolved(path: Path, info: ValidationInfo) -> Path:
    """A path of a config as the loaders read it, absolute: a relative one from the config
    file's folder (validation context ``base``), else from the current folder."""
    base = (info.context or {}).get("base")
    path = path.expanduser()
    return Path(os.path.abspath(Path(base or Path.cwd()) / path))


class GridConfig(_Frozen):
    """``grid:`` — where the grid comes from (one of :data:`GRID_SOURCES`) and its preparation.

    A relative path is read from the config file's folder (:attr:`path` is absolute); the
    config, its dump and its fingerprint keep the path as spelt.
    """

    case: str | None = None
    file: Path | None = None
    pandapower: Path | None = None
    pypsa: Path | None = None
    kron: KronMode = KronMode.NEGATIVE
    merge_below: PositiveFloat | None = None
    _path: Path | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _one_source(self, info: ValidationInfo):
        given = [k for k in GRID_SOURCES if getattr(self, k) is not None]
        if len(given) != 1:
            choices = ", ".join(f"{k!r} ({what})" for k, what in GRID_SOURCES.items())
            raise ValueError(f"give exactly one of {choices}")
        if given[0] != "case":
            self._path = _resolved(getattr(self, given[0]), info)
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        """Leave ``pandapower`` and ``pypsa`` out where unset: a ``case`` or ``file`` config
        dumps (and fingerprints) as before they existed."""
        out = handler(self)
        for key in ("pandapower", "pypsa"):
            if out.get(key) is None:
                out.pop(key, None)
        return out

    @property
    def kind(self) -> str:
        """The source key given: ``case``, ``file``, ``pandapower`` or ``pypsa``."""
        return next(k for k in GRID_SOURCES if getattr(self, k) is not None)

    @property
    def path(self) -> Path | None:
        """The grid file the loaders read (absolute); None for a shipped ``case``."""
        return self._path

    @property
    def spec(self) -> str:
        """The shipped case's name, or the absolute path of the grid file."""
        return self.case if self.case is not None else str(self._path)


#: The profile parameters an ``inertia:`` entry can give (a subset of each profile's
#: parameters in :data:`gridnoise.inertia.PROFILE_PARAMETERS`), in the order labels show them.
_PROFILE_KEYS = ("m", "d", "H", "fraction", "seed", "path", "droop", "m_v", "d_v")
#: Profiles whose machines have primary control: their dump (so the fingerprint) always
#: carries the effective ``droop``, the default included (results before primary control had none).
_DROOP_PROFILES = (InertiaProfile.REALISTIC, InertiaProfile.LOW_INERTIA)
_REQUIRED_HINTS = {"fraction": "0..1", "path": "CSV of bus, m, d"}


class InertiaConfig(_Frozen):
    """One entry of ``inertia:`` — a named profile and its parameters (sweep axis ``inertia``)."""

    profile: InertiaProfile
    label: str | None = None
    m: Annotated[float, Field(ge=0, allow_inf_nan=False), _NOT_BOOL] | None = None
    d: PositiveFloat | None = None
    H: PositiveFloat | None = None
    fraction: Annotated[float, Field(ge=0, le=1), _NOT_BOOL] | None = None
    seed: Annotated[Integer, Field(ge=0, le=SEED_MAX)] | None = None
    path: Path | None = None
    droop: Annotated[float, Field(ge=0, lt=1), _NOT_BOOL] | None = None  # pu; 0: no primary control
    m_v: Annotated[float, Field(ge=0, allow_inf_nan=False), _NOT_BOOL] | None = None  # s
    d_v: PositiveFloat | None = None  # pu power per pu frequency
    _path: Path | None = PrivateAttr(default=None)  # ``path`` as read: absolute

    @field_validator("m", "d")
    @classmethod
    def _machine_scale(cls, v, info):
        if v is not None and v > MACHINE_MAX:
            unit = "pu s^2" if info.field_name == "m" else "pu s"
            raise ValueError(
                f"{v:g} {unit} exceeds {MACHINE_MAX:g} {unit}, far past any machine (the "
                "numerics are checked to there)"
            )
        return v

    @model_validator(mode="after")
    def _params(self, info: ValidationInfo):
        # the profile's parameters (gridnoise.inertia's table) that a config entry can give
        allowed = PROFILE_PARAMETERS[self.profile] & set(_PROFILE_KEYS)
        given = {k for k in _PROFILE_KEYS if getattr(self, k) is not None}
        extra = given - allowed
        if extra:
            raise ValueError(
                f"profile {self.profile.value!r} takes {sorted(allowed) or 'no parameters'}, "
                f"not {sorted(extra)}"
            )
        required = REQUIRED_PARAMETERS.get(self.profile)
        if required is not None and getattr(self, required) is None:
            raise ValueError(
                f"profile {self.profile.value!r} needs {required!r} ({_REQUIRED_HINTS[required]})"
            )
        if (self.m_v is None) != (self.d_v is None):
            raise ValueError("give both 'm_v' and 'd_v' (grid-forming inverters) or neither")
        if self.path is not None:
            self._path = _resolved(self.path, info)
        if self.profile in _DROOP_PROFILES and self.droop is None:
            # the effective droop, so that a dumped config parses back to an equal one
            object.__setattr__(self, "droop", DEFAULT_DROOP)
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        """Leave the new keys out where unset; droop, where it acts, is always set (the
        default filled in by validation): realistic stores before primary control have
        another fingerprint than those with it."""
        out = handler(self)
        for key in ("droop", "m_v", "d_v"):
            if out.get(key) is None:
                out.pop(key, None)
        return out

    def params(self) -> dict[str, Any]:
        """Profile parameters for :func:`gridnoise.inertia.inertia_profile` (``path``
        absolute: a relative one is read from the config file's folder)."""
        out = self._given()
        if "path" in out:
            out["path"] = self._path
        return out

    def _given(self) -> dict[str, Any]:
        """The profile parameters as the config spells them."""
        return {k: getattr(self, k) for k in _PROFILE_KEYS if getattr(self, k) is not None}

    @property
    def name(self) -> str:
        """The axis label: ``label`` or the profile with its parameters (``droop`` shown
        where it differs from the default 5 %: ``realistic`` is ``realistic(droop=0.05)``)."""
        if self.label:
            return self.label
        shown = {k: v for k, v in self._given().items() if k != "droop" or v != DEFAULT_DROOP}
        p = ",".join(f"{k}={v}" for k, v in shown.items())
        return f"{self.profile.value}({p})" if p else self.profile.value


def _tau_list(v):
    return [v] if isinstance(v, int | float) else v


class _NoiseBase(_Frozen):
    sigma: PositiveFloat
    tau0: list[PositiveFloat]

    _as_list = field_validator("tau0", mode="before")(_tau_list)

    @field_validator("tau0")
    @classmethod
    def _distinct(cls, v):
        if not v:
            raise ValueError("give at least one correlation time (s)")
        if len(set(v)) != len(v):
            raise ValueError("correlation times must be distinct")
        lo, hi = TAU0_RANGE
        out = [t for t in v if not lo <= t <= hi]
        if out:
            raise ValueError(
                f"{out[0]:g} s is outside {lo:g}..{hi:g} s, the correlation times "
                "the numerics support"
            )
        return v

    @field_validator("sigma")
    @classmethod
    def _sigma(cls, v):
        if v > SIGMA_MAX:
            raise ValueError(
                f"{v:g} pu exceeds {SIGMA_MAX:g} pu (a standard deviation of the "
                "feed-in in units of the base power)"
            )
        return v


class LevyNoiseConfig(_NoiseBase):
    """``noise: {model: levy, ...}`` — Lévy-driven OU; σ (pu), a3, excess a4, τ0 (s).

    ``skewness`` and ``kurtosis`` are one value for every τ0, or a list with one value per
    entry of ``tau0`` (the paper's Fig. 3 uses other a3, a4 at long and at short τ0).
    """

    model: Literal["levy"]
    skewness: Number | list[Number] = 0.0
    kurtosis: Number | list[Number] = 0.0

    @model_validator(mode="after")
    def _reachable(self):
        from gridnoise.noise import LevyNoise

        for key in ("skewness", "kurtosis"):
            v = getattr(self, key)
            if isinstance(v, list) and len(v) != len(self.tau0):
                raise ValueError(
                    f"give {key} as one value or one per tau0 ({len(self.tau0)} "
                    f"values), got {len(v)}"
                )
        for k, tau0 in enumerate(self.tau0):
            try:
                noise = LevyNoise(tau0=tau0, **self.at_index(k))
            except ValueError as exc:
                raise ValueError(str(exc)) from None
            if not all(np.isfinite(c) for c in noise.rates.values()):
                raise ValueError(
                    f"the cumulant rates c_p = p kappa_p/tau0 overflow at tau0 = "
                    f"{tau0:g} s (sigma {self.sigma:g} pu, kurtosis "
                    f"{self.at_index(k)['kurtosis']:g})"
                )
        return self

    def at(self, tau0: float) -> dict[str, float]:
        """Parameters of the process at correlation time ``tau0`` (s), without ``tau0``."""
        return self.at_index(int(np.argmin(np.abs(np.asarray(self.tau0) - float(tau0)))))

    def at_index(self, k: int) -> dict[str, float]:
        """Parameters of the process at ``tau0[k]``, without ``tau0``."""
        skew, kurt = (v[k] if isinstance(v, list) else v for v in (self.skewness, self.kurtosis))
        return {"sigma": self.sigma, "skewness": skew, "kurtosis": kurt}


class LognormalNoiseConfig(_NoiseBase):
    """``noise: {model: lognormal, ...}`` — the paper's construction (Supplement eq:noise)."""

    model: Literal["lognormal"]
    log_std: Annotated[float, Field(gt=0, le=3), _NOT_BOOL] = 0.5
    asymmetry: Annotated[float, Field(ge=-1, le=1), _NOT_BOOL] = 0.0

    def at(self, tau0: float) -> dict[str, float]:
        """Parameters of the process at correlation time ``tau0`` (s), without ``tau0``."""
        return self.at_index(0)

    def at_index(self, k: int) -> dict[str, float]:
        """Parameters of the process at ``tau0[k]``, without ``tau0`` (the same for every k)."""
        return {"sigma": self.sigma, "log_std": self.log_std, "asymmetry": self.asymmetry}


class SourcesConfig(_Frozen):
    """``sources:`` — numbers of random sources × placements, or explicit bus sets."""

    n_sources: list[Annotated[Integer, Field(ge=1)]] | None = None
    placements: Annotated[Integer, Field(ge=1)] = 1
    candidates: Candidates = Candidates.all
    nested: bool = False
    nodes: list[list[Integer]] | None = None
    #: ρ of the common-factor model δP_s = √ρ C + √(1−ρ) I_s; a list sweeps
    #: it (axis ``correlation``). 0, the default, is independent sources (no axis).
    correlation: Number | list[Number] = 0.0
    placement: Placement = Placement.uniform
    radius: Annotated[Integer, Field(ge=1)] | None = None  # hops, with placement: clustered

    _as_list = field_validator("n_sources", mode="before")(_tau_list)

    @field_validator("correlation")
    @classmethod
    def _correlation(cls, v):
        values = v if isinstance(v, list) else [v]
        if not values:
            raise ValueError("give at least one correlation, e.g. [0, 0.3]")
        if len(set(values)) != len(values):
            raise ValueError("correlation values must be distinct")
        bad = [r for r in values if not (np.isfinite(r) and 0.0 <= r < 1.0)]
        if bad:
            raise ValueError(
                f"{bad[0]!r} is outside [0, 1) (the correlation coefficient rho of any two "
                "sources' feed-in)"
            )
        return v

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        """Leave ``correlation`` out at its default, ``placement`` and ``radius`` at
        uniform: a store without them is today's."""
        out = handler(self)
        if out.get("correlation") == 0.0 and not isinstance(out.get("correlation"), list):
            out.pop("correlation")
        if self.placement is Placement.uniform:
            out.pop("placement", None)
            out.pop("radius", None)
        return out

    @property
    def correlations(self) -> list[float]:
        """The correlation values, as a list (``[0.0]`` for independent sources)."""
        return list(self.correlation) if isinstance(self.correlation, list) else [self.correlation]

    @property
    def correlation_axis(self) -> bool:
        """Whether the sweep has the axis ``correlation`` (the key given, not plain 0)."""
        return isinstance(self.correlation, list) or self.correlation != 0.0

    @model_validator(mode="after")
    def _clustered(self):
        if self.placement is Placement.clustered and self.nodes is not None:
            raise ValueError("placement: clustered draws random sources; not with 'nodes'")
        if (self.placement is Placement.clustered) != (self.radius is not None):
            raise ValueError(
                "radius: give it (hops, >= 1) with placement: clustered, and only then"
            )
        return self

    @model_validator(mode="after")
    def _one_way(self):
        if (self.n_sources is None) == (self.nodes is None):
            raise ValueError("give either 'n_sources' (with 'placements') or explicit 'nodes'")
        if self.nodes is not None:
            if not self.nodes:
                raise ValueError("nodes: give at least one source set, e.g. nodes: [[12], [3, 40]]")
            if any(len(s) == 0 for s in self.nodes):
                raise ValueError("nodes: every source set needs at least one bus")
            if any(len(set(s)) != len(s) for s in self.nodes):
                raise ValueError("nodes: a source set names a bus twice")
            seen: dict[frozenset, int] = {}
            for k, s in enumerate(self.nodes):
                if frozenset(s) in seen:
                    raise ValueError(
                        f"nodes: source sets {seen[frozenset(s)]} and {k} (from 0) "
                        f"are the same buses {sorted(s)}"
                    )
                seen[frozenset(s)] = k
        elif not self.n_sources:
            raise ValueError("n_sources: give at least one number of sources, e.g. [1, 4]")
        elif len(set(self.n_sources)) != len(self.n_sources):
            raise ValueError("n_sources: values must be distinct")
        return self


class SimulationConfig(_Frozen):
    """``simulation:`` — the ensemble integration of every job (``false``: theory only)."""

    dynamics: Dynamics = Dynamics.NONLINEAR
    scheme: SchemeSetting = Scheme.AUTO
    dt: PositiveFloat | None = None
    duration: PositiveFloat = 500.0
    burn_in: Annotated[float, Field(ge=0, allow_inf_nan=False), _NOT_BOOL] = 20.0
    realisations: Annotated[Integer, Field(ge=1, le=100_000)] = 16
    observe: list[Integer] = Field(default_factory=list)
    histogram_bins: Annotated[Integer, Field(ge=2, le=10_000)] = 60
    record_noise: Annotated[Integer, Field(ge=0, le=1_000_000)] = 0
    # realisations per block of the kernels (default: at most 64, evened out; see
    # gridnoise.dynamics._blocking for the measurements that set it); an
    # execution setting: results are bitwise the same, and the fingerprint ignores it
    block: Annotated[Integer, Field(ge=1, le=100_000)] | None = None

    @model_validator(mode="after")
    def _whole_steps(self):
        if self.dt is None:  # the per-job rule picks a step that divides both
            return self
        if self.dt >= self.duration:
            raise ValueError(
                f"dt: {self.dt:g} s must be shorter than duration ({self.duration:g} s)"
            )
        for key in ("duration", "burn_in"):
            steps = getattr(self, key) / self.dt
            if not math.isfinite(steps):
                raise ValueError(
                    f"{key}: {getattr(self, key):g} s is {steps} steps of dt = {self.dt:g} s"
                )
            if abs(steps - round(steps)) > _STEP_TOL * max(1.0, steps):
                lo, hi = np.floor(steps) * self.dt, np.ceil(steps) * self.dt
                raise ValueError(
                    f"{key}: {getattr(self, key):g} s is not a whole number of steps "
                    f"of dt = {self.dt:g} s (e.g. {lo:.6g} or {hi:.6g})"
                )
        return self


class DisturbanceConfig(_Frozen):
    """``disturbance:`` — a step loss of power at one bus (paper Fig. 1) instead of noise.

    At time ``at`` (s) the injection of bus ``bus`` (a case bus number) drops by
    ``delta_p`` MW (negative: a gain), converted to pu with the case's base MVA; the
    nonlinear swing equations are integrated from the operating point over ``duration``
    seconds (from t = 0), and every node's largest |d²θ/dt²| is recorded in consecutive
    windows of ``window`` seconds starting at ``at``.
    """

    bus: Integer
    delta_p: Annotated[float, Field(allow_inf_nan=False), _NOT_BOOL]
    at: Annotated[float, Field(ge=0, allow_inf_nan=False), _NOT_BOOL] = 0.0
    window: PositiveFloat = 0.5
    duration: PositiveFloat = 2.5
    dt: PositiveFloat | None = None
    scheme: SchemeSetting = Scheme.AUTO
    arrival_fraction: Annotated[float, Field(gt=0, lt=1), _NOT_BOOL] = 0.1

    @model_validator(mode="after")
    def _times(self):
        if self.delta_p == 0:
            raise ValueError("delta_p: give a non-zero power loss (MW)")
        if self.at >= self.duration:
            raise ValueError("'at' must be earlier than 'duration'")
        if self.window > self.duration - self.at:
            raise ValueError("'window' must fit in duration - at")
        return self

    @property
    def n_windows(self) -> int:
        """Whole windows between ``at`` and ``duration``."""
        return int(np.floor((self.duration - self.at) / self.window + 1e-9))


class Observable(enum.StrEnum):
    """A stationary statistic stored per job (``observables:``)."""

    angle = "angle"  # angle deviation relative to the angle reference (rad), over node
    frequency = "frequency"  # frequency deviation θ̇/2π (Hz), over node
    flow = "flow"  # line-flow deviation (pu), over line


class AngleReference(enum.StrEnum):
    """``angle_reference:`` — what the angle deviations are taken relative to."""

    mean = "mean"  # the plain network mean
    inertia = "inertia"  # the centre of inertia (weights m; d where Σm = 0)


class ThresholdsConfig(_Frozen):
    """``thresholds:`` — levels of the exceedance and level-crossing statistics."""

    frequency: PositiveFloat = 0.2  # Hz: |δf| exceedance and +level upcrossings
    loading: PositiveFloat = 1.0  # fraction of a line's rating


#: The observable keys' defaults: a config at these has today's store (and fingerprint).
OBSERVABLE_DEFAULTS = {
    "observables": ["angle"],
    "thresholds": {"frequency": 0.2, "loading": 1.0},
    "angle_reference": "mean",
}


class TheoryConfig(_Frozen):
    """``theory:`` — extra theory stored with every job."""

    green_functions: bool = False  # Σ_s G_p(s, i), p = 1..4 (paper Fig. G)


class ReportConfig(_Frozen):
    """``report:`` — extra figures of ``gridnoise report`` (stored with the config)."""

    node_panels: bool = False  # per-node skewness and kurtosis for each M (paper Fig. 3)
    map: bool = False  # store bus coordinates and branches; draw sources on a map


_SIZE_UNITS = {
    "b": 1,
    "kb": 10**3,
    "mb": 10**6,
    "gb": 10**9,
    "tb": 10**12,
    "kib": 2**10,
    "mib": 2**20,
    "gib": 2**30,
    "tib": 2**40,
}


class LimitsConfig(_Frozen):
    """``limits:`` — wall time and memory of one job, enforced on the workers.

    A job past either is stopped (its process killed), recorded failed with a message
    naming the limit, and the sweep goes on. Execution-only: not part of the store's
    identity, so a store can be resumed with other limits. The defaults are far above
    any shipped config's jobs (the longest, ``configs/fig4.yaml``'s and ``fig6.yaml``'s,
    ~8 h per job on one core of the slowest machine measured) so that only a runaway job
    meets them.
    """

    job_seconds: PositiveFloat = 172_800.0  # s (48 h)
    job_memory: str = "80%"  # of the worker host's physical memory, or a size: "4 GiB"

    @field_validator("job_memory", mode="before")
    @classmethod
    def _size(cls, v):
        if isinstance(v, str) and _parse_size(v) is not None:
            return v.strip()
        raise ValueError(
            "give a size with its unit, e.g. '4 GiB' or '500 MB', or a share of "
            f"the host's memory, e.g. '80%'; got {v!r}"
        )

    def job_limits(self):
        """The :class:`sweep.JobLimits` of this section."""
        from sweep import JobLimits

        size = _parse_size(self.job_memory)
        kind = "job_memory_fraction" if self.job_memory.endswith("%") else "job_memory"
        return JobLimits(
            job_seconds=self.job_seconds,
            **{kind: size},
            names=("limits.job_seconds", "limits.job_memory"),
        )


def _parse_size(text: str) -> float | int | None:
    """``"80%"`` -> 0.8 (a share), ``"4 GiB"`` -> bytes; None if neither."""
    import re

    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z%]*)\s*", text)
    if m is None:
        return None
    value, unit = float(m.group(1)), m.group(2).lower()
    if not math.isfinite(value * _SIZE_UNITS.get(unit, 1)):
        return None  # '1e400 GB': no size
    if unit == "%":
        return value / 100 if 0 < value <= 100 else None
    if unit not in _SIZE_UNITS or value <= 0 or value * _SIZE_UNITS[unit] < 2**20:
        return None  # below 1 MiB no Python job runs: a missing unit, not a limit
    return int(value * _SIZE_UNITS[unit])


class SweepConfig(_Frozen):
    """A whole sweep: the validated form of one YAML file."""

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    seed: Annotated[Integer, Field(ge=0, le=SEED_MAX)]
    grid: GridConfig
    inertia: list[InertiaConfig]
    noise: (
        Annotated[LevyNoiseConfig | LognormalNoiseConfig, Field(discriminator="model")] | None
    ) = None
    sources: SourcesConfig | None = None
    simulation: SimulationConfig | Literal[False] = SimulationConfig()
    disturbance: DisturbanceConfig | None = None
    theory: TheoryConfig = TheoryConfig()
    report: ReportConfig = ReportConfig()
    limits: LimitsConfig = LimitsConfig()
    cluster: dict[str, Any] | None = None
    observables: list[Observable] = Field(default_factory=lambda: [Observable.angle])
    thresholds: ThresholdsConfig = ThresholdsConfig()
    angle_reference: AngleReference = AngleReference.mean

    @field_validator("observables")
    @classmethod
    def _observables(cls, v):
        if len(set(v)) != len(v):
            raise ValueError("observables: a name is given twice")
        if Observable.angle not in v:
            raise ValueError(
                "must include 'angle' (the angle statistics are "
                "always stored), e.g. [angle, frequency, flow]"
            )
        return v

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        """Leave the observable keys out at their defaults: a store without them is today's."""
        out = handler(self)
        for key, default in OBSERVABLE_DEFAULTS.items():
            value = out.get(key)
            plain = [str(x) for x in value] if key == "observables" else value
            if key == "angle_reference" and value is not None:
                plain = str(value)
            if key == "thresholds" and value is not None and not isinstance(value, dict):
                plain = dict(value)
            if plain == default:
                out.pop(key, None)
        return out

    @field_validator("inertia", mode="before")
    @classmethod
    def _inertia_list(cls, v):
        return [v] if isinstance(v, dict) else v

    @field_validator("simulation", mode="before")
    @classmethod
    def _sim(cls, v):
        if v is True:
            return SimulationConfig()
        return v

    @model_validator(mode="after")
    def _checks(self):
        names = [i.name for i in self.inertia]
        if not names:
            raise ValueError("inertia: give at least one profile")
        if len(set(names)) != len(names):
            raise ValueError(
                "inertia: two entries have the same label; add 'label' to tell them apart"
            )
        if self.cluster is not None:
            from sweep import check_jobqueue_spec

            try:
                check_jobqueue_spec(self.cluster)
            except (ValueError, TypeError, ImportError) as exc:
                raise ValueError(f"cluster: {exc}") from None
        if self.disturbance is not None:
            noisy = [
                k
                for k in (
                    "noise",
                    "sources",
                    "simulation",
                    "theory",
                    "observables",
                    "thresholds",
                    "angle_reference",
                )
                if k in self.model_fields_set
            ]
            if noisy:
                raise ValueError(
                    f"{noisy[0]}: not used with 'disturbance' (a disturbance job has "
                    "no noise; its time step and duration are disturbance keys)"
                )
            return self
        for key in ("noise", "sources"):
            if getattr(self, key) is None:
                raise ValueError(f"{key}: required key missing (or give 'disturbance' instead)")
        sim = self.simulation
        if sim is not False and sim.burn_in >= sim.duration:
            raise ValueError("simulation.burn_in must be shorter than simulation.duration")
        if sim is not False and isinstance(self.noise, LevyNoiseConfig):
            self._jumps_per_step(self.noise, sim)
        _check_correlation(self.noise, self.sources)
        return self

    @staticmethod
    def _jumps_per_step(noise: LevyNoiseConfig, sim: SimulationConfig) -> None:
        """The Lévy sampler draws dt/(a4 τ0) jumps per step and source: bound them."""
        for k, tau0 in enumerate(noise.tau0):
            a4 = noise.at_index(k)["kurtosis"]
            dt = sim.dt if sim.dt is not None else min(0.01, tau0 / 20)  # the rule's largest
            if a4 > 0 and dt / (a4 * tau0) > MAX_JUMPS_PER_STEP:
                raise ValueError(
                    f"noise.tau0: {tau0:g} s with kurtosis {a4:g} needs {dt / (a4 * tau0):.3g} "
                    f"jumps per step of dt = {dt:g} s and source (the Lévy sampler supports up "
                    f"to {MAX_JUMPS_PER_STEP:g}): raise tau0 or kurtosis, or lower dt"
                )

    @property
    def simulate(self) -> bool:
        return self.disturbance is None and self.simulation is not False


def _check_correlation(noise, sources: SourcesConfig) -> None:
    """Every ρ > 0 of ``sources.correlation`` with every τ0's noise: reachable components."""
    from gridnoise.noise import CommonFactorNoise

    for rho in (r for r in sources.correlations if r > 0.0):
        for k, tau0 in enumerate(noise.tau0):
            try:
                CommonFactorNoise.of(noise.model, rho, tau0=tau0, **noise.at_index(k))
            except ValueError as exc:
                keys = "noise.skewness, noise.kurtosis" if noise.model == "levy" else "noise"
                raise ValueError(
                    f"sources.correlation: {exc}; lower the correlation or change {keys}"
                ) from None


def _format(exc: ValidationError) -> str:
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])  # typos first

    def union_tag(p) -> bool:  # pydantic names union members in locations: drop them
        return isinstance(p, str) and (
            p in ("levy", "lognormal", "float", "int", "bool") or p[:1].isupper() or "[" in p
        )

    loc = ".".join(str(p) for p in err["loc"] if not union_tag(p))
    msg = err["msg"].removeprefix("Value error, ")
    inner = re.match(r"([A-Za-z_][A-Za-z0-9_.]*): ", msg)  # a validator naming its own key
    if loc and inner:
        loc, msg = f"{loc}.{inner.group(1)}", msg[inner.end() :]
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    if err["type"] == "missing":
        msg = "required key missing"
    return f"{loc}: {msg}" if loc else msg


#: Limits of a config, checked while its YAML is read, before anything is built from it:
#: bytes of a file; nesting of mappings and lists (in the text, and once aliases are
#: copied out); values once aliases are copied out; digits of an integer. Shipped configs
#: use a few KB, 5 levels, some hundred values and 39 digits (a 128-bit seed).
MAX_CONFIG_BYTES = 4 * 2**20
MAX_DEPTH = 32
MAX_VALUES = 2_000_000
MAX_INT_DIGITS = 100


class RefusedYAML(yaml.YAMLError):
    """YAML text that the config reader refuses although it is YAML (past a limit, a key
    given twice); the message starts with the line."""


class _DuplicateKey(RefusedYAML):
    """A mapping key given twice."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses a mapping key given twice (YAML itself keeps the last),
    nesting deeper than :data:`MAX_DEPTH` (before the recursive composer meets Python's
    recursion limit) and integers of more than :data:`MAX_INT_DIGITS` digits."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                line = self.peek_event().start_mark.line + 1
                raise RefusedYAML(f"line {line}: nested more than {MAX_DEPTH} deep")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # '<<: *base': the base merges below
                continue
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base class reports it
                continue
            if first is not None:
                raise _DuplicateKey(f"line {line}: {key}: key given twice (first on line {first})")
            seen[key] = line
        return super().construct_mapping(node, deep=deep)

    def construct_bounded_int(self, node):
        digits = sum(c.isdigit() for c in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise RefusedYAML(
                f"line {node.start_mark.line + 1}: an integer of {digits} digits "
                f"(at most {MAX_INT_DIGITS})"
            )
        return self.construct_yaml_int(node)


_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _UniqueKeyLoader.construct_bounded_int)


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a node graph whose aliases copy out to more than :data:`MAX_VALUES` values or
    :data:`MAX_DEPTH` levels, or that contains itself (iterative: no recursion limit)."""
    done: dict[int, tuple[int, int]] = {}  # id -> (values, depth) once copied out
    path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        kids = _children(node)
        if not children_done:
            if id(node) in done:
                continue
            path.add(id(node))
            stack.append((node, True))
            for kid in kids:
                if id(kid) in path:
                    raise RefusedYAML(
                        f"line {kid.start_mark.line + 1}: an alias refers to a mapping or list "
                        "that contains it"
                    )
                if id(kid) not in done:
                    stack.append((kid, False))
            continue
        path.discard(id(node))
        values = 1 + sum(done[id(k)][0] for k in kids)
        depth = 1 + max((done[id(k)][1] for k in kids), default=0)
        if values > MAX_VALUES or depth > MAX_DEPTH:
            what = f"{values:,} values" if values > MAX_VALUES else f"{depth} levels"
            limit = f"{MAX_VALUES:,}" if values > MAX_VALUES else f"{MAX_DEPTH}"
            raise RefusedYAML(
                f"line {node.start_mark.line + 1}: aliases copy out to {what} (at most {limit})"
            )
        done[id(node)] = (values, depth)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def load_yaml(text: str) -> Any:
    """The YAML value of ``text`` with the config's limits (a key given twice in one
    mapping, nesting past :data:`MAX_DEPTH`, more than :data:`MAX_VALUES` values once
    aliases are copied out, integers of more than :data:`MAX_INT_DIGITS` digits).

    Raises
    ------
    yaml.YAMLError
        For text that is not YAML or is past a limit (the message names the line).
    """
    loader = _UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_value(text: str, source: str = "<config>") -> Any:
    """The YAML value of ``text`` (:func:`load_yaml`), not yet validated.

    Raises
    ------
    ConfigError
        One line: the text is not YAML, repeats a key, or is past a limit.
    """
    try:
        return load_yaml(text)
    except RefusedYAML as exc:
        raise ConfigError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(
            f"{source}:{where} not valid YAML ({getattr(exc, 'problem', exc)})"
        ) from None


def read_mapping(text: str, source: str = "<config>") -> dict:
    """The YAML mapping of a config's text, not yet validated (:func:`read_value`).

    Raises
    ------
    ConfigError
        One line: the text is not YAML, not a mapping, repeats a key, or is past a limit.
    """
    data = read_value(text, source)
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of keys (name, seed, grid, ...)")
    return data


def parse_config(
    text: str, source: str = "<config>", *, base: str | Path | None = None
) -> SweepConfig:
    """Parse and validate YAML text.

    A key given twice in one mapping is an error (plain YAML keeps the last). Relative
    paths (``grid.file``, ``grid.pandapower``, ``grid.pypsa``, an inertia ``path``) are read
    from the folder ``base`` (default: the current folder); the config keeps them as spelt.

    Raises
    ------
    ConfigError
        One line: the file, the key and what is wrong with it.
    """
    data = read_mapping(text, source)
    try:
        return SweepConfig.model_validate(data, context={"base": base})
    except ValidationError as exc:
        raise ConfigError(f"{source}: {_format(exc)}") from None


def load_config(path: str | Path) -> tuple[SweepConfig, str]:
    """Read and validate a YAML sweep file: ``(config, text)``.

    Relative paths in the file are read from the file's folder, not the current one.
    """
    p = Path(path)
    text = read_config_text(p)
    return parse_config(text, str(p), base=p.absolute().parent), text


def read_config_text(path: str | Path) -> str:
    """The text of a config file: UTF-8, at most :data:`MAX_CONFIG_BYTES`.

    Raises
    ------
    ConfigError
        One line: the file cannot be read, is larger, or is not UTF-8 text.
    """
    p = Path(path)
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_CONFIG_BYTES + 1)  # a bounded read: /dev/zero, a huge file
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read config ({exc.strerror or exc})") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(
            f"{p}: larger than {MAX_CONFIG_BYTES // 2**20} MiB, not a config (configs are a few KB)"
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ConfigError(
            f"{p}: line {line} not UTF-8 text (byte {raw[exc.start]:#04x}); "
            "save the config as UTF-8"
        ) from None


def parse_inertia_label(text: str) -> InertiaConfig:
    """An inertia entry from its axis-label spelling, e.g. ``homogeneous(m=2,d=1)``.

    The spelling of :attr:`InertiaConfig.name`: a profile name, optionally followed by
    ``(key=value, ...)`` with the profile's parameters (values read as YAML scalars).

    Raises
    ------
    ConfigError
        Naming what is wrong, e.g. an unknown profile or a missing parameter.

    Examples
    --------
    >>> parse_inertia_label("homogeneous(m=2,d=1)").params()
    {'m': 2.0, 'd': 1.0}
    >>> parse_inertia_label("file(path=machines.csv)").name
    'file(path=machines.csv)'
    """
    match = re.fullmatch(r"\s*([A-Za-z_]+)\s*(?:\((.*)\))?\s*", text)
    if match is None:
        raise ConfigError(f"{text!r} is not a profile, e.g. 'realistic' or 'homogeneous(m=2,d=1)'")
    data: dict[str, Any] = {"profile": match.group(1)}
    for item in filter(str.strip, (match.group(2) or "").split(",")):
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ConfigError(f"{text!r}: parameter {item.strip()!r} is not key=value")
        try:
            data[key.strip()] = yaml.safe_load(value) if value.strip() else None
        except yaml.YAMLError:
            raise ConfigError(
                f"{text!r}: parameter {item.strip()!r} has no readable value"
            ) from None
    try:
        return InertiaConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{text!r}: {_format(exc)}") from None
