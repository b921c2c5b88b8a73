"""Costs bounded before a sweep runs: the space's size, one job's time and memory.

:func:`check_space` and :func:`check_job_cost` run in :func:`gridnoise.jobs.prepare_sweep`, before a store exists.
It refuses, in one line naming the estimate and the key to change (a
:class:`~gridnoise.config.ConfigError`),

- a space that one client cannot plan: more jobs than :data:`sweep.MAX_JOBS` or more
  random placements than :data:`sweep.MAX_DRAWS` (:mod:`sweep._planning`);
- a job whose integration needs more than ``limits.job_seconds`` even at
  :data:`NODE_STEPS_PER_SECOND`, a deliberately optimistic rate;
- a job whose memory (its result and the integrator's arrays, a lower bound) exceeds
  what a worker has: ``limits.job_memory``, and the worker host's memory (this host's
  physical memory for local workers, a batch job's ``cluster.memory`` over its
  ``processes``, :data:`MAX_HOST_MEMORY` where the workers are unknown).

Every estimate is a lower bound of the real cost (the theory's quadrature, set-up and
the engine's processes are not counted), so only jobs that cannot finish are refused.
Each job kind gives its largest job's cost (:class:`JobCost`, ``kind.job_cost``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gridnoise.config import ConfigError, SweepConfig

__all__ = [
    "MAX_HOST_MEMORY",
    "NODE_STEPS_PER_SECOND",
    "JobCost",
    "check_job_cost",
    "check_space",
    "worker_memory",
]

#: The integration rate assumed for the time bound (node-steps per second: nodes ×
#: realisations × steps per second of one job). About three times the fastest rate
#: measured end to end: 339 M node-steps/s, ``configs/fig4.yaml``'s job on two threads
#: of a Zen 5 EPYC (``python benchmarks/paper_runtimes.py``; one thread's kernel peaks at
#: ~236 M, ``python benchmarks/integrator.py``). Optimistic on purpose: a job refused at
#: this rate cannot finish within ``limits.job_seconds`` (unless it gets more than ~6
#: threads, a sweep of fewer jobs than cores on a large host).
NODE_STEPS_PER_SECOND = 1e9
#: The memory assumed for a worker host nobody named (``--scheduler``, a batch cluster
#: without ``memory``): 64 TiB, beyond any single machine's.
MAX_HOST_MEMORY = 64 * 2**40
#: Config keys of the sweep axes, for the planning messages.
_AXIS_KEYS = {
    "inertia": "inertia",
    "tau0": "noise.tau0",
    "correlation": "sources.correlation",
    "n_sources": "sources.n_sources",
    "placement": "sources.placements",
}


@dataclass(frozen=True)
class JobCost:
    """A lower bound of the cost of a sweep's largest job.

    Attributes
    ----------
    node_steps : float
        Nodes × realisations × steps of its integration (dimensionless; 0: none).
    steps_what : str
        How ``node_steps`` is made, e.g. ``"118 nodes x 16 realisations x 25,000 steps"``.
    time_keys : str
        The keys that set it, e.g. ``"simulation.duration, simulation.dt or
        simulation.realisations"``.
    memory : float
        Bytes of the integrator's arrays and of the largest parts of the result.
    memory_what : str
        What they are, e.g. ``"the integrator's state and sums of 118 nodes x 16
        realisations"``.
    memory_keys : str
        The keys that set them.
    """

    node_steps: float = 0.0
    steps_what: str = ""
    time_keys: str = ""
    memory: float = 0.0
    memory_what: str = ""
    memory_keys: str = ""

    @property
    def seconds(self) -> float:
        """The time bound (s): ``node_steps`` at :data:`NODE_STEPS_PER_SECOND`."""
        return self.node_steps / NODE_STEPS_PER_SECOND


def _first(keys: str) -> str:
    """The first key of ``"a, b or c"``: the one a message starts with."""
    return keys.replace(" or ", ", ").split(", ")[0]


def _duration(seconds: float) -> str:
    """``"52 s"``, ``"3.2 h"``, ``"11 days"``, ``"3.1e+04 years"``."""
    for unit, size in (("years", 365.25 * 86400), ("days", 86400), ("h", 3600)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def _bytes(n: float) -> str:
    """``"6.1 GiB"``, ``"1.68 PiB"``."""
    for unit in ("EiB", "PiB", "TiB", "GiB", "MiB", "KiB"):
        size = 2 ** (10 * ("KMGTPE".index(unit[0]) + 1))
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def worker_memory(cfg: SweepConfig, placement: str = "config") -> tuple[float, str]:
    """The memory one job may use on a worker (bytes), and where the figure comes from.

    Parameters
    ----------
    cfg : SweepConfig
        Its ``limits.job_memory`` (a size, or a share of the host) and ``cluster``.
    placement : {"config", "local", "scheduler"}
        Where the workers run: as the config says (``cluster:``, else local workers),
        local workers (``--workers``), or an existing scheduler's (``--scheduler``).
    """
    import psutil

    limits = cfg.limits.job_limits()
    host, where = _host_memory(cfg, placement, psutil.virtual_memory().total)
    found = [(host, where)]
    if limits.job_memory is not None:
        found.append((float(limits.job_memory), f"limits.job_memory = {cfg.limits.job_memory}"))
    if limits.job_memory_fraction is not None:
        found.append(
            (
                limits.job_memory_fraction * host,
                f"limits.job_memory = {cfg.limits.job_memory} of {where}",
            )
        )
    return min(found)


def _host_memory(cfg: SweepConfig, placement: str, this_host: int) -> tuple[float, str]:
    if placement == "scheduler":
        return float(MAX_HOST_MEMORY), "a host's memory (the scheduler's workers are unknown)"
    cluster = cfg.cluster if placement == "config" else None
    if not cluster:
        return float(this_host), f"this host's {_bytes(this_host)}"
    from dask.utils import parse_bytes

    try:
        total = float(parse_bytes(cluster["memory"]))
        processes = int(cluster.get("processes", cluster.get("cores", 1)))
    except (KeyError, TypeError, ValueError):
        return float(MAX_HOST_MEMORY), "a host's memory (cluster.memory not given)"
    per = total / max(processes, 1)
    return per, f"a worker's {_bytes(per)} (cluster.memory over its processes)"


def check_space(space) -> None:
    """Refuse a space that one client cannot plan (:func:`sweep.check_plannable`), naming
    the config keys of its axes; O(1), sizes only.

    Raises
    ------
    ConfigError
        One line: the space's size, the limit, the keys to change.
    """
    from sweep import RandomAxis, SpaceTooLargeError, check_plannable

    try:
        check_plannable(space)
    except SpaceTooLargeError as exc:
        shape = " x ".join(f"{n} {d}" for d, n in zip(space.dims, space.shape, strict=True))
        keys = [_AXIS_KEYS.get(d, d) for d in space.dims]
        if exc.what == "jobs":
            raise ConfigError(
                f"{keys[-1]}: the sweep has {exc.count:,} jobs ({shape}), more than the "
                f"{exc.limit:,} one store plans (sweep.MAX_JOBS); split it into several "
                f"configs (fewer values of {', '.join(reversed(keys))} each)"
            ) from None
        random = [a.name for a in space.axes if isinstance(a, RandomAxis)]
        key = _AXIS_KEYS.get(random[0], random[0]) if random else keys[-1]
        raise ConfigError(
            f"{key}: the sweep draws {exc.count:,} random placements ({shape}), more than "
            f"the {exc.limit:,} one store draws while it plans (sweep.MAX_DRAWS); lower "
            f"{key} or split the sweep into several configs"
        ) from None


def _check_time(cfg: SweepConfig, cost: JobCost) -> None:
    limit = cfg.limits.job_seconds
    if cost.seconds > limit:
        raise ConfigError(
            f"{_first(cost.time_keys)}: one job integrates at least "
            f"{cost.node_steps:.3g} node-steps ({cost.steps_what}), "
            f"{_duration(cost.seconds)} even at {NODE_STEPS_PER_SECOND:.0e} node-steps/s, past "
            f"limits.job_seconds = {limit:g} s; change {cost.time_keys}, or raise "
            "limits.job_seconds"
        )


def _check_memory(cfg: SweepConfig, cost: JobCost, placement: str) -> None:
    limit, where = worker_memory(cfg, placement)
    if cost.memory > limit:
        raise ConfigError(
            f"{_first(cost.memory_keys)}: one job needs at least "
            f"{_bytes(cost.memory)} of memory ({cost.memory_what}), more than {where} "
            f"allows ({_bytes(limit)}); change {cost.memory_keys}, or limits.job_memory "
            "where the workers have more"
        )


def check_job_cost(cfg: SweepConfig, cost: JobCost, placement: str = "config") -> None:
    """Refuse a sweep whose largest job cannot finish within its limits.

    Parameters
    ----------
    cfg : SweepConfig
        The effective config (``limits``, ``cluster``).
    cost : JobCost
        The largest job's cost, from the kind (``kind.job_cost``), checked before its
        result template is built (which can be as large as the job's memory).
    placement : {"config", "local", "scheduler"}
        Where the workers run (:func:`worker_memory`).

    Raises
    ------
    ConfigError
        One line: the estimate, the limit, the keys to change.
    """
    if not (math.isfinite(cost.node_steps) and math.isfinite(cost.memory)):
        key = _first(cost.time_keys or cost.memory_keys or "sweep")
        raise ConfigError(f"{key}: one job's cost is beyond any number ({cost.steps_what})")
    _check_time(cfg, cost)
    _check_memory(cfg, cost, placement)
