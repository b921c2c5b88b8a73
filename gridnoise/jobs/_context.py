"""What every job of one config shares (:class:`JobContext`), and helpers of both kinds.

Every worker process builds the grid, operating point and theory caches once per config
(:func:`context`, cached by the config text), so jobs pay only for their own work. The
client builds the same context from the config it parsed (:func:`build_context`).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from gridnoise.config import (
    ConfigError,
    InertiaConfig,
    LimitsConfig,
    ReportConfig,
    SweepConfig,
    parse_config,
)
from gridnoise.contract import AXES, INERTIA
from gridnoise.grids import Grid, load_grid
from gridnoise.operating_point import OperatingPoint, solve_operating_point

__all__ = [
    "EXECUTION_KEYS",
    "PLACEMENT_RULE",
    "JobContext",
    "build_context",
    "check_stable_step",
    "context",
    "inertia_axis",
    "job_config",
    "job_config_text",
    "systems",
]

#: Top-level config keys that only say where and how jobs run (``cluster``, ``limits``) or how
#: reports look (``report``): jobs never see them, and a store's fingerprint ignores them, so a
#: sweep moves between a laptop, a scheduler and a batch system. ``report.map`` is the one
#: exception: it adds the map variables to every job's result, so jobs get it.
EXECUTION_KEYS = ("cluster", "report", "limits")


@dataclass(eq=False)
class JobContext:
    """What every job of one config shares: grid, operating point, candidates, caches."""

    cfg: SweepConfig
    grid: Grid
    op: OperatingPoint
    candidates: np.ndarray
    placement_rule: int = 2  # PLACEMENT_RULE, or 1 for a store begun before it
    _profiles: dict = field(default_factory=dict)
    _theory: dict = field(default_factory=dict)
    _modes: object = None
    _solver: object = None

    def profile(self, label: str) -> tuple[np.ndarray, np.ndarray]:
        """``(m, d)`` arrays of the inertia entry labelled ``label``."""
        if label not in self._profiles:
            from gridnoise.inertia import inertia_profile

            entry = next(i for i in self.cfg.inertia if i.name == label)
            self._profiles[label] = inertia_profile(self.grid, entry.profile, **entry.params())
        return self._profiles[label]

    def system(self, label: str):
        """The :class:`~gridnoise.dynamics.SwingSystem` of one inertia entry."""
        from gridnoise.dynamics import SwingSystem

        m, d = self.profile(label)
        return SwingSystem.from_grid(self.grid, self.op.theta, m, d)

    def modes(self):
        """Modes of the (unweighted) Laplacian at the operating point, computed once."""
        if self._modes is None:
            from gridnoise.theory import laplacian_modes

            self._modes = laplacian_modes(self.op.laplacian)
        return self._modes

    def solver(self):
        """The factorised Laplacian at the operating point (:class:`LaplacianSolver`), once."""
        if self._solver is None:
            from gridnoise.network import LaplacianSolver

            self._solver = LaplacianSolver(self.op.laplacian)
        return self._solver

    def theory_cache(self, label: str) -> dict:
        """Reusable modal / state-space decomposition for :func:`stationary_cumulants`."""
        if label not in self._theory:
            m, d = self.profile(label)
            homogeneous = np.ptp(m) == 0 and np.ptp(d) == 0
            self._theory[label] = {"modes": self.modes()} if homogeneous else {}
        return self._theory[label]


#: How random placements are drawn (the store attribute ``source_placement_rule``): 2,
#: ``candidates: loads`` are the buses with load and a placement repeats no earlier one
#: where the candidates allow; 1 (stores without the attribute), the rule before:
#: ``loads`` were the buses without generation, and placements could repeat.
PLACEMENT_RULE = 2


def _candidates(cfg: SweepConfig, grid: Grid, rule: int = PLACEMENT_RULE) -> np.ndarray:
    kind = cfg.sources.candidates.value if cfg.sources is not None else "all"
    out = grid.candidate_buses("legacy_loads" if kind == "loads" and rule < 2 else kind)
    if kind == "renewables" and not len(out):
        raise ConfigError(
            f"sources.candidates: grid {grid.name!r} has no renewable buses (no static "
            "generators, no mpc.genfuel wind/solar/pv/wave/tidal generator); choose "
            "candidates: all, generators or loads"
        )
    if kind == "loads" and not len(out):
        raise ConfigError(
            f"sources.candidates: grid {grid.name!r} has no bus with a load; choose "
            "candidates: all or generators"
        )
    return out


def job_config_text(config_text: str, base: str | Path | None = None) -> str:
    """The part of a config that shapes results: what the jobs get (YAML text).

    The config without its :data:`EXECUTION_KEYS` (``report`` keeps ``map: true`` when set).
    Parsing it never imports dask-jobqueue, which cannot be imported off the main thread.

    Parameters
    ----------
    config_text : str
        A valid sweep config (YAML text).
    base : path, optional
        The config file's folder: relative paths in the text become absolute ones from it
        (an inertia entry so changed keeps its axis label), so that a worker in another
        folder reads the same files.
    """
    from gridnoise.overrides import path_values

    data = yaml.safe_load(config_text)
    report = data.get("report") or {}
    data = {k: v for k, v in data.items() if k not in EXECUTION_KEYS}
    if isinstance(report, dict) and report.get("map"):
        data["report"] = {"map": True}
    for where, value in path_values(data).items() if base is not None else ():
        if Path(value).expanduser().is_absolute():
            continue
        *up, key = where
        node = data
        for part in up:
            node = node[int(part)] if isinstance(node, list) else node[part]
        if where[0] == "inertia" and not node.get("label"):
            node["label"] = InertiaConfig.model_validate(node).name  # the label as spelt
        node[key] = os.path.abspath(Path(base) / Path(value).expanduser())
    return yaml.safe_dump(data, sort_keys=False)


def job_config(cfg: SweepConfig) -> SweepConfig:
    """``cfg`` as the jobs see it: what :func:`job_config_text` keeps, without a reparse."""
    report = ReportConfig(map=True) if cfg.report.map else ReportConfig()
    return cfg.model_copy(update={"cluster": None, "limits": LimitsConfig(), "report": report})


def build_context(cfg: SweepConfig, placement_rule: int = PLACEMENT_RULE) -> JobContext:
    """The job context of a parsed job config (:func:`job_config`): grid, operating point.

    ``placement_rule`` (:data:`PLACEMENT_RULE`) picks the candidates of random placements.
    """
    g = cfg.grid
    grid = load_grid(g.spec, kind=g.kind, kron=g.kron, merge_below=g.merge_below)
    return JobContext(
        cfg=cfg,
        grid=grid,
        op=solve_operating_point(grid),
        candidates=_candidates(cfg, grid, placement_rule),
        placement_rule=placement_rule,
    )


@functools.lru_cache(maxsize=4)
def context(config_text: str) -> JobContext:
    """The job context of a config (cached per process: workers build it once).

    Built from :func:`job_config_text`: ``ctx.cfg`` has no execution keys. The config is
    parsed here once per process and config text.
    """
    return build_context(parse_config(job_config_text(config_text)))


def inertia_axis(cfg: SweepConfig):
    """The axis ``inertia``: one label per config entry, the profile's name beside it
    (coordinate ``inertia_profile``, e.g. ``ds.where(ds.inertia_profile == "realistic")``)."""
    from sweep import Axis

    units, long_name = AXES[INERTIA]
    return Axis(
        INERTIA,
        [i.name for i in cfg.inertia],
        units=units,
        long_name=long_name,
        coords={"inertia_profile": [i.profile for i in cfg.inertia]},
    )


def systems(cfg: SweepConfig, ctx: JobContext) -> dict:
    """``{label: SwingSystem}`` of every inertia entry; a profile's problem as ``inertia.k: ...``.

    Raises
    ------
    ConfigError
        If an entry's profile cannot be built on the grid (an inertia file included).
    """
    out = {}
    for k, entry in enumerate(cfg.inertia):
        try:
            out[entry.name] = ctx.system(entry.name)
        except ValueError as exc:  # InertiaFileError included: a file the user named
            raise ConfigError(f"inertia.{k}: {exc}") from None
    return out


def check_stable_step(key: str, system, scheme, dt: float, label: str, grid_name: str) -> None:
    """:func:`gridnoise.dynamics.check_stable_dt` as a config error naming ``key``.

    Raises
    ------
    ConfigError
        ``key: dt s exceeds the largest stable <scheme> step ...`` for inertia ``label``.
    """
    from gridnoise.dynamics import UnstableStepError, check_stable_dt

    try:
        check_stable_dt(system, scheme, dt)
    except UnstableStepError as exc:
        raise ConfigError(
            f"{key}: {dt:g} s exceeds the largest stable {exc.scheme.value} step "
            f"{exc.limit:.3g} s for inertia {label!r} on {grid_name} "
            "(lower dt, or use scheme: auto / stiff)"
        ) from None
