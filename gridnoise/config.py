"""Sweep configuration: YAML in, a typed, frozen, validated :class:`SweepConfig` out.

The schema is documented by the annotated ``configs/quickstart.yaml``. Every mistake — an
unknown key, a wrong type, an out-of-range value — raises :class:`ConfigError` with a
one-line message naming the key; ``gridnoise run`` turns it into exit code 2 before
anything is written.
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

__all__ = [
    "ConfigError", "SweepConfig", "GridConfig", "InertiaConfig", "LevyNoiseConfig",
    "LognormalNoiseConfig", "SourcesConfig", "SimulationConfig", "DisturbanceConfig",
    "TheoryConfig", "ReportConfig", "LimitsConfig", "load_config", "parse_config",
]


class ConfigError(ValueError):
    """An invalid sweep configuration (one line, naming the key)."""


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]


# The config's spellings of gridnoise.dynamics.Dynamics and Scheme, kept here so that
# reading a config does not import the numba kernels (`gridnoise grids` stays fast).
class Dynamics(enum.StrEnum):
    nonlinear = "nonlinear"
    linear = "linear"


class Scheme(enum.StrEnum):
    auto = "auto"
    rk4 = "rk4"
    stiff = "stiff"

    @property
    def kernel(self) -> str:
        """The :class:`gridnoise.dynamics.Scheme` value: ``stiff`` is ``ros34pw2``."""
        return "ros34pw2" if self is Scheme.stiff else self.value


class Candidates(enum.StrEnum):
    all = "all"
    generators = "generators"
    loads = "loads"


class GridConfig(_Frozen):
    """``grid:`` — a shipped case or a MATPOWER file, and its preparation."""

    case: str | None = None
    file: Path | None = None
    kron: Literal["negative", "zero_injection", "generators", "none"] = "negative"
    merge_below: PositiveFloat | None = None

    @model_validator(mode="after")
    def _one_source(self):
        if (self.case is None) == (self.file is None):
            raise ValueError("give exactly one of 'case' (a shipped grid) or 'file' (a .m path)")
        return self

    @property
    def spec(self) -> str:
        return self.case if self.case is not None else str(self.file)


class InertiaConfig(_Frozen):
    """One entry of ``inertia:`` — a named profile and its parameters (sweep axis ``inertia``)."""

    profile: Literal["homogeneous", "realistic", "low_inertia", "kuramoto", "file"]
    label: str | None = None
    m: Annotated[float, Field(ge=0)] | None = None
    d: PositiveFloat | None = None
    H: PositiveFloat | None = None
    fraction: Annotated[float, Field(ge=0, le=1)] | None = None
    seed: int | None = None
    path: Path | None = None

    @model_validator(mode="after")
    def _params(self):
        allowed = {"homogeneous": {"m", "d"}, "realistic": {"H"}, "low_inertia": {"fraction", "seed", "H"},
                   "kuramoto": set(), "file": {"path"}}[self.profile]
        given = {k for k in ("m", "d", "H", "fraction", "seed", "path") if getattr(self, k) is not None}
        extra = given - allowed
        if extra:
            raise ValueError(f"profile {self.profile!r} takes {sorted(allowed) or 'no parameters'}, "
                             f"not {sorted(extra)}")
        if self.profile == "low_inertia" and self.fraction is None:
            raise ValueError("profile 'low_inertia' needs 'fraction' (0..1)")
        if self.profile == "file" and self.path is None:
            raise ValueError("profile 'file' needs 'path' (CSV of bus, m, d)")
        return self

    def params(self) -> dict[str, Any]:
        """Profile parameters for :func:`gridnoise.inertia.inertia_profile`."""
        return {k: getattr(self, k) for k in ("m", "d", "H", "fraction", "seed", "path")
                if getattr(self, k) is not None}

    @property
    def name(self) -> str:
        """The axis label: ``label`` or the profile with its parameters."""
        if self.label:
            return self.label
        p = ",".join(f"{k}={v}" for k, v in self.params().items())
        return f"{self.profile}({p})" if p else self.profile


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
        return v


class LevyNoiseConfig(_NoiseBase):
    """``noise: {model: levy, ...}`` — Lévy-driven OU; σ (pu), a3, excess a4, τ0 (s).

    ``skewness`` and ``kurtosis`` are one value for every τ0, or a list with one value per
    entry of ``tau0`` (the paper's Fig. 3 uses other a3, a4 at long and at short τ0).
    """

    model: Literal["levy"]
    skewness: float | list[float] = 0.0
    kurtosis: float | list[float] = 0.0

    @model_validator(mode="after")
    def _reachable(self):
        from gridnoise.noise import LevyNoise

        for key in ("skewness", "kurtosis"):
            v = getattr(self, key)
            if isinstance(v, list) and len(v) != len(self.tau0):
                raise ValueError(f"give {key} as one value or one per tau0 ({len(self.tau0)} "
                                 f"values), got {len(v)}")
        for tau0 in self.tau0:
            try:
                LevyNoise(tau0=tau0, **self.at(tau0))
            except ValueError as exc:
                raise ValueError(str(exc)) from None
        return self

    def at(self, tau0: float) -> dict[str, float]:
        """Parameters of the process at correlation time ``tau0`` (s), without ``tau0``."""
        k = int(np.argmin(np.abs(np.asarray(self.tau0) - float(tau0))))
        skew, kurt = (v[k] if isinstance(v, list) else v for v in (self.skewness, self.kurtosis))
        return {"sigma": self.sigma, "skewness": skew, "kurtosis": kurt}


class LognormalNoiseConfig(_NoiseBase):
    """``noise: {model: lognormal, ...}`` — the paper's construction (Supplement eq:noise)."""

    model: Literal["lognormal"]
    log_std: Annotated[float, Field(gt=0, le=3)] = 0.5
    asymmetry: Annotated[float, Field(ge=-1, le=1)] = 0.0

    def at(self, tau0: float) -> dict[str, float]:
        """Parameters of the process at correlation time ``tau0`` (s), without ``tau0``."""
        return {"sigma": self.sigma, "log_std": self.log_std, "asymmetry": self.asymmetry}


class SourcesConfig(_Frozen):
    """``sources:`` — numbers of random sources × placements, or explicit bus sets."""

    n_sources: list[Annotated[int, Field(ge=1)]] | None = None
    placements: Annotated[int, Field(ge=1)] = 1
    candidates: Candidates = Candidates.all
    nested: bool = False
    nodes: list[list[int]] | None = None

    _as_list = field_validator("n_sources", mode="before")(_tau_list)

    @model_validator(mode="after")
    def _one_way(self):
        if (self.n_sources is None) == (self.nodes is None):
            raise ValueError("give either 'n_sources' (with 'placements') or explicit 'nodes'")
        if self.nodes is not None:
            if any(len(s) == 0 for s in self.nodes):
                raise ValueError("nodes: every source set needs at least one bus")
            if any(len(set(s)) != len(s) for s in self.nodes):
                raise ValueError("nodes: a source set names a bus twice")
        elif len(set(self.n_sources)) != len(self.n_sources):
            raise ValueError("n_sources: values must be distinct")
        return self


class SimulationConfig(_Frozen):
    """``simulation:`` — the ensemble integration of every job (``false``: theory only)."""

    dynamics: Dynamics = Dynamics.nonlinear
    scheme: Scheme = Scheme.auto
    dt: PositiveFloat | None = None
    duration: PositiveFloat = 500.0
    burn_in: Annotated[float, Field(ge=0)] = 20.0
    realisations: Annotated[int, Field(ge=1, le=100_000)] = 16
    observe: list[int] = Field(default_factory=list)
    histogram_bins: Annotated[int, Field(ge=2, le=10_000)] = 60
    record_noise: Annotated[int, Field(ge=0, le=1_000_000)] = 0


class DisturbanceConfig(_Frozen):
    """``disturbance:`` — a step loss of power at one bus (paper Fig. 1) instead of noise.

    At time ``at`` (s) the injection of bus ``bus`` (a case bus number) drops by
    ``delta_p`` MW (negative: a gain), converted to pu with the case's base MVA; the
    nonlinear swing equations are integrated from the operating point over ``duration``
    seconds (from t = 0), and every node's largest |d²θ/dt²| is recorded in consecutive
    windows of ``window`` seconds starting at ``at``.
    """

    bus: int
    delta_p: Annotated[float, Field(allow_inf_nan=False)]
    at: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0
    window: PositiveFloat = 0.5
    duration: PositiveFloat = 2.5
    dt: PositiveFloat | None = None
    scheme: Scheme = Scheme.auto
    arrival_fraction: Annotated[float, Field(gt=0, lt=1)] = 0.1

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


class TheoryConfig(_Frozen):
    """``theory:`` — extra theory stored with every job."""

    green_functions: bool = False  # Σ_s G_p(s, i), p = 1..4 (paper Fig. G)


class ReportConfig(_Frozen):
    """``report:`` — extra figures of ``gridnoise report`` (stored with the config)."""

    node_panels: bool = False  # per-node skewness and kurtosis for each M (paper Fig. 3)
    map: bool = False          # store bus coordinates and branches; draw sources on a map


_SIZE_UNITS = {"b": 1, "kb": 10**3, "mb": 10**6, "gb": 10**9, "tb": 10**12,
               "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}


class LimitsConfig(_Frozen):
    """``limits:`` — wall time and memory of one job, enforced on the workers.

    A job past either is stopped (its process killed), recorded failed with a message
    naming the limit, and the sweep goes on. Execution-only: not part of the store's
    identity, so a store can be resumed with other limits. The defaults are far above
    any shipped config's jobs (the largest, ``configs/fig6.yaml``, ~15 h per job on one
    core) so that only a runaway job meets them.
    """

    job_seconds: PositiveFloat = 172_800.0  # s (48 h)
    job_memory: str = "80%"  # of the worker host's physical memory, or a size: "4 GiB"

    @field_validator("job_memory", mode="before")
    @classmethod
    def _size(cls, v):
        if isinstance(v, str) and _parse_size(v) is not None:
            return v.strip()
        raise ValueError("give a size with its unit, e.g. '4 GiB' or '500 MB', or a share of "
                         f"the host's memory, e.g. '80%'; got {v!r}")

    def job_limits(self):
        """The :class:`sweep.JobLimits` of this section."""
        from sweep import JobLimits

        size = _parse_size(self.job_memory)
        kind = "job_memory_fraction" if self.job_memory.endswith("%") else "job_memory"
        return JobLimits(job_seconds=self.job_seconds, **{kind: size},
                         names=("limits.job_seconds", "limits.job_memory"))


def _parse_size(text: str) -> float | int | None:
    """``"80%"`` -> 0.8 (a share), ``"4 GiB"`` -> bytes; None if neither."""
    import re

    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z%]*)\s*", text)
    if m is None:
        return None
    value, unit = float(m.group(1)), m.group(2).lower()
    if unit == "%":
        return value / 100 if 0 < value <= 100 else None
    if unit not in _SIZE_UNITS or value <= 0 or value * _SIZE_UNITS[unit] < 2**20:
        return None  # below 1 MiB no Python job runs: a missing unit, not a limit
    return int(value * _SIZE_UNITS[unit])


class SweepConfig(_Frozen):
    """A whole sweep: the validated form of one YAML file."""

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    seed: Annotated[int, Field(ge=0)]
    grid: GridConfig
    inertia: list[InertiaConfig]
    noise: Annotated[LevyNoiseConfig | LognormalNoiseConfig, Field(discriminator="model")] | None = None
    sources: SourcesConfig | None = None
    simulation: SimulationConfig | Literal[False] = SimulationConfig()
    disturbance: DisturbanceConfig | None = None
    theory: TheoryConfig = TheoryConfig()
    report: ReportConfig = ReportConfig()
    limits: LimitsConfig = LimitsConfig()
    cluster: dict[str, Any] | None = None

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
            raise ValueError("inertia: two entries have the same label; add 'label' to tell them apart")
        if self.cluster is not None:
            from sweep import check_jobqueue_spec

            try:
                check_jobqueue_spec(self.cluster)
            except (ValueError, TypeError, ImportError) as exc:
                raise ValueError(f"cluster: {exc}") from None
        if self.disturbance is not None:
            noisy = [k for k in ("noise", "sources", "simulation", "theory") if k in self.model_fields_set]
            if noisy:
                raise ValueError(f"{noisy[0]}: not used with 'disturbance' (a disturbance job has "
                                 "no noise; its time step and duration are disturbance keys)")
            return self
        for key in ("noise", "sources"):
            if getattr(self, key) is None:
                raise ValueError(f"{key}: required key missing (or give 'disturbance' instead)")
        sim = self.simulation
        if sim is not False and sim.burn_in >= sim.duration:
            raise ValueError("simulation.burn_in must be shorter than simulation.duration")
        return self

    @property
    def simulate(self) -> bool:
        return self.disturbance is None and self.simulation is not False


def _format(exc: ValidationError) -> str:
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])  # typos first
    def union_tag(p) -> bool:  # pydantic names union members in locations: drop them
        return isinstance(p, str) and (p in ("levy", "lognormal", "float", "int", "bool")
                                       or p[:1].isupper() or "[" in p)

    loc = ".".join(str(p) for p in err["loc"] if not union_tag(p))
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    if err["type"] == "missing":
        msg = "required key missing"
    return f"{loc}: {msg}" if loc else msg


def parse_config(text: str, source: str = "<config>") -> SweepConfig:
    """Parse and validate YAML text.

    Raises
    ------
    ConfigError
        One line: the file, the key and what is wrong with it.
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{source}:{where} not valid YAML ({getattr(exc, 'problem', exc)})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of keys (name, seed, grid, ...)")
    try:
        return SweepConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{source}: {_format(exc)}") from None


def load_config(path: str | Path) -> tuple[SweepConfig, str]:
    """Read and validate a YAML sweep file: ``(config, text)``."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read config ({exc.strerror})") from None
    return parse_config(text, str(p)), text

