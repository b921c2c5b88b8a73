"""Where the jobs run: a local cluster, an existing scheduler, or a batch-system cluster."""

from __future__ import annotations

import importlib.util
import inspect
import logging
import os
import sys
import threading
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import dask
from distributed import Client, LocalCluster, WorkerPlugin
from distributed.core import Status

from ._errors import SweepError
from ._threads import ENV as THREADS_ENV

__all__ = [
    "JOBQUEUE_KINDS",
    "Placement",
    "check_jobqueue_spec",
    "check_placement",
    "connect",
    "dashboard_link",
    "default_workers",
    "make_jobqueue_cluster",
]

logger = logging.getLogger(__name__)

#: ``cluster.kind`` values and the dask-jobqueue classes they start.
JOBQUEUE_KINDS = {
    "slurm": "SLURMCluster",
    "pbs": "PBSCluster",
    "sge": "SGECluster",
    "lsf": "LSFCluster",
    "htcondor": "HTCondorCluster",
    "oar": "OARCluster",
    "moab": "MoabCluster",
}

# constructor arguments that the engine owns or that make no sense in a config file
_NOT_CONFIGURABLE = {
    "self",
    "scheduler",
    "loop",
    "security",
    "asynchronous",
    "job_cls",
    "scheduler_cls",
    "config_name",
    "n_workers",
    "extra",
    "job_extra",
    "env_extra",
    "header_skip",
    "kwargs",
    "job_kwargs",
    "base_class_kwargs",
}


def default_workers() -> int:
    """Number of cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _jobqueue_class(kind: str) -> type | None:
    """The dask-jobqueue class of ``kind``; None off the main thread before its first import.

    Importing dask_jobqueue installs a signal handler, which only the main thread may do;
    a section checked elsewhere gets its keys checked when the cluster is made.
    """
    if (
        "dask_jobqueue" not in sys.modules
        and threading.current_thread() is not threading.main_thread()
    ):
        logger.debug("cluster: keys of %r not checked off the main thread", kind)
        return None
    import dask_jobqueue

    return getattr(dask_jobqueue, JOBQUEUE_KINDS[kind])


def _allowed_keys(cls: Any) -> set[str]:  # a dask-jobqueue cluster class
    import dask_jobqueue.core

    keys: set[str] = set()
    for obj in (cls.__init__, cls.job_cls.__init__, dask_jobqueue.core.Job.__init__):
        keys |= set(inspect.signature(obj).parameters)
    return keys - _NOT_CONFIGURABLE


def _count(spec: Mapping[str, Any], key: str, where: str = "cluster") -> int:
    value = spec[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{where}.{key} must be a non-negative integer, got {value!r}")
    return value


def check_jobqueue_spec(
    spec: Mapping[str, Any],
) -> tuple[type | None, dict[str, Any], int | None, dict[str, int] | None]:
    """Validate a ``cluster:`` section without starting anything.

    Returns
    -------
    cls, kwargs, jobs, adapt
        The dask-jobqueue class (None off the main thread if dask_jobqueue was not imported
        yet: then the keys are not checked), its constructor arguments, and the scaling.

    Raises
    ------
    ImportError, ValueError
        As :func:`make_jobqueue_cluster`.
    """
    try:
        found = importlib.util.find_spec("dask_jobqueue") is not None
    except (ImportError, ValueError):  # a broken or hidden installation
        found = False
    if not found:
        raise ImportError(
            "a `cluster:` section needs dask-jobqueue; install the `cluster` "
            "extra (pip install 'gridnoise[cluster]') or dask-jobqueue"
        )
    if not isinstance(spec, Mapping):
        raise ValueError(f"cluster must be a mapping, got {type(spec).__name__}")
    spec = dict(spec)
    kind = spec.pop("kind", None)
    if kind not in JOBQUEUE_KINDS:
        raise ValueError(f"cluster.kind must be one of {sorted(JOBQUEUE_KINDS)}, got {kind!r}")
    cls = _jobqueue_class(kind)
    jobs = _count(spec, "jobs") if "jobs" in spec else None
    spec.pop("jobs", None)
    adapt = spec.pop("adapt", None)
    if jobs is not None and adapt is not None:
        raise ValueError("cluster: give `jobs` or `adapt`, not both")
    if adapt is not None:
        if not isinstance(adapt, Mapping) or set(adapt) - {"minimum_jobs", "maximum_jobs"}:
            raise ValueError(
                f"cluster.adapt must be a mapping with keys minimum_jobs, "
                f"maximum_jobs, got {adapt!r}"
            )
        adapt = {k: _count(adapt, k, "cluster.adapt") for k in adapt}
    allowed = _allowed_keys(cls) if cls is not None else set(spec)
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise ValueError(
            f"cluster: unknown keys {unknown} for kind {kind!r}; allowed: "
            f"{sorted(allowed | {'kind', 'jobs', 'adapt'})}"
        )
    _check_values(spec)
    if "cores" in spec:
        spec.setdefault("processes", spec["cores"])
    return cls, spec, jobs, adapt


#: Keys of a dask-jobqueue spec whose values must be lists of strings (a string would be
#: read character by character).
_LISTS_OF_TEXT = (
    "job_extra_directives",
    "job_directives_skip",
    "job_script_prologue",
    "worker_extra_args",
)


def _check_values(spec: Mapping[str, Any]) -> None:
    """The values dask-jobqueue would fail on when the cluster starts, checked before:
    ``cores`` and ``processes`` positive integers, ``memory`` a size with its unit (null:
    dask-jobqueue's configured default)."""
    for key in ("cores", "processes"):
        value = spec.get(key)
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, int) or value < 1
        ):
            raise ValueError(f"cluster.{key} must be a positive integer, got {value!r}")
    if spec.get("memory") is not None:
        value = spec["memory"]
        try:
            ok = isinstance(value, str) and dask.utils.parse_bytes(value) > 0
        except (ValueError, TypeError, OverflowError):
            ok = False
        if not ok:
            raise ValueError(
                f"cluster.memory must be a size with its unit, e.g. '16 GB', got {value!r}"
            )
    for key in _LISTS_OF_TEXT:
        value = spec.get(key)
        if value is not None and not (
            isinstance(value, list) and all(isinstance(v, str) for v in value)
        ):
            raise ValueError(f"cluster.{key} must be a list of strings, got {value!r}")


def make_jobqueue_cluster(
    spec: Mapping[str, Any], worker_config: Mapping[str, Any] | None = None
) -> Any:
    """Start a dask-jobqueue cluster from a ``cluster:`` config section.

    Parameters
    ----------
    spec : mapping
        ``kind`` (one of :data:`JOBQUEUE_KINDS`); ``jobs``, the number of batch
        jobs to keep (one that ends early, cancelled or at its walltime, is
        submitted again), or ``adapt: {minimum_jobs, maximum_jobs}`` to let the
        cluster scale with the queue of jobs; every other key is passed to the
        dask-jobqueue class (``cores``, ``memory``, ``walltime``, ``queue``,
        ``account``, ``job_extra_directives``, ``job_script_prologue``, ...).
        ``processes`` defaults to ``cores``: one single-threaded worker per core.
    worker_config : mapping, optional
        Dask settings for the workers (``{"distributed.admin.tick.interval": "1s"}``),
        exported as ``DASK_*`` variables at the top of each batch job's script, before
        the spec's own ``job_script_prologue``.

    Returns
    -------
    dask_jobqueue.JobQueueCluster

    Raises
    ------
    ImportError
        If dask-jobqueue is not installed (the ``cluster`` extra).
    ValueError
        On an unknown kind or key, naming the allowed ones.
    """
    cls, kwargs, jobs, adapt = check_jobqueue_spec(spec)
    if cls is None:
        raise RuntimeError("a batch-system cluster can only be started from the main thread")
    if kwargs.get("processes", 1) != kwargs.get("cores", 1):
        logger.warning(
            "cluster: processes=%s != cores=%s gives multi-threaded workers; "
            "jobs assume one thread each",
            kwargs.get("processes"),
            kwargs.get("cores"),
        )
    if worker_config:
        kwargs["job_script_prologue"] = [
            *(f"export {_dask_variable(k)}={v}" for k, v in worker_config.items()),
            *(kwargs.get("job_script_prologue") or []),
        ]
    cluster = cls(**kwargs)
    if adapt is not None:
        cluster.adapt(**adapt)
    elif jobs:
        # adapt between jobs and jobs, not scale(jobs): a job lost to scancel, a node
        # failure or its walltime is then submitted again
        cluster.adapt(minimum_jobs=jobs, maximum_jobs=jobs)
    return cluster


def check_placement(
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    cluster: Mapping[str, Any] | None = None,
    client: Client | None = None,
) -> None:
    """Check the arguments of :func:`connect` before anything is started or written."""
    given = [
        k
        for k, v in (
            ("workers", workers),
            ("scheduler", scheduler),
            ("cluster", cluster),
            ("client", client),
        )
        if v is not None
    ]
    if len(given) > 1:
        raise ValueError(f"give at most one of workers, scheduler, cluster, client; got {given}")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if scheduler is not None and not isinstance(scheduler, str):
        raise ValueError(f"scheduler must be an address string, got {scheduler!r}")
    if cluster is not None:
        check_jobqueue_spec(cluster)


class Placement:
    """Where a run's jobs ran, for its run record: local workers, a scheduler, or batch jobs.

    :meth:`observe` collects the batch-system job ids of a dask-jobqueue cluster while it
    runs (jobs come and go with ``adapt``, cancellation and walltime); :meth:`describe`
    gives ``{"kind": "local", "workers": n}``, ``{"kind": "scheduler", "address": ...}``,
    or ``{"kind": "slurm", "address": ..., "job_ids": [...]}`` (any :data:`JOBQUEUE_KINDS`
    kind).
    """

    def __init__(self, client: Client) -> None:
        self._address = client.scheduler.address
        self._cluster = getattr(client, "cluster", None)
        self._job_ids: set[str] = set()
        self._workers = len(getattr(self._cluster, "workers", ()))
        #: threads each job of a local cluster was given (:mod:`sweep._threads`)
        self.threads_per_job = 1
        self.observe()

    @property
    def kind(self) -> str:
        """``local``, ``scheduler`` (a client of a running scheduler) or a batch system."""
        if self._cluster is None:
            return "scheduler"
        name = type(self._cluster).__name__
        return next((k for k, cls in JOBQUEUE_KINDS.items() if cls == name), "local")

    def observe(self) -> None:
        """Note the batch jobs the cluster holds now (cheap: call it often)."""
        if self.kind not in JOBQUEUE_KINDS or self._cluster is None:
            return
        for _ in range(3):  # the cluster's event loop may change the dict meanwhile
            try:
                jobs = list(self._cluster.workers.values())
                break
            except RuntimeError:
                continue
        else:
            return
        self._job_ids.update(str(j.job_id) for j in jobs if getattr(j, "job_id", None))

    def describe(self) -> dict[str, Any]:
        """The run record's ``placement``."""
        kind = self.kind
        out: dict[str, Any] = {"kind": kind, "address": self._address}
        if kind == "local":
            out["workers"] = self._workers
            out["threads_per_job"] = self.threads_per_job
        if kind in JOBQUEUE_KINDS:
            out["job_ids"] = sorted(self._job_ids, key=lambda j: (len(j), j))
        return out


def dashboard_link(client: Client) -> str | None:
    """The dashboard address, or None where the dashboard cannot run (no bokeh)."""
    if importlib.util.find_spec("bokeh") is None:
        return None
    try:
        return client.dashboard_link
    except (AttributeError, KeyError):
        return None


@contextmanager
def connect(
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    cluster: Mapping[str, Any] | None = None,
    client: Client | None = None,
    profile: bool = True,
    job_threads: int = 1,
) -> Iterator[Client]:
    """A client for the sweep: the given one, or one on a cluster started for it.

    Parameters
    ----------
    workers : int, optional
        Worker processes of a ``LocalCluster`` (one thread each); default: all cores.
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``) to join.
    cluster : mapping, optional
        A dask-jobqueue spec (see :func:`make_jobqueue_cluster`).
    client : distributed.Client, optional
        An existing client, used as is and left open.
    profile : bool, default True
        Keep dask's statistical profiler on the workers started here (the dashboard's
        Profile page). Off where jobs run in child processes of the workers (per-job
        limits), which it cannot see. Workers started here tick their event loop once a
        second, not every 20 ms (:data:`_TICK`).
    job_threads : int, default 1
        Threads each job of a ``LocalCluster`` started here may use
        (:func:`sweep._threads.job_threads`, set in its workers' environment).

    At most one of `workers`, `scheduler`, `cluster` and `client` may be given.
    Clusters and clients started here are closed on exit.
    """
    check_placement(workers=workers, scheduler=scheduler, cluster=cluster, client=client)
    started = {**_TICK, **({} if profile else _NO_PROFILE)}
    with dask.config.set({**_LOG_LENGTH, **started}):
        yield from _connect(workers, scheduler, cluster, client, started, job_threads)


def _dask_variable(key: str) -> str:
    """The environment variable of a dask setting: ``a.b-c`` -> ``DASK_A__B_C``."""
    return "DASK_" + key.upper().replace(".", "__").replace("-", "_")


#: distributed keeps the last messages of each connection for debugging (1000 by default):
#: with hundreds of jobs' parameters in one message, that held every job of a 10^5-job
#: sweep in the client, where a LocalCluster's or dask-jobqueue's scheduler runs. Keep few.
_LOG_LENGTH = {"distributed.admin.low-level-log-length": 16}
#: Dask's housekeeping on the processes a sweep starts (its scheduler, nannies and
#: workers). Idle for 30 s (``python benchmarks/sweep.py``, 2-core AMD EPYC, medians of
#: three runs) a LocalCluster worker used 5.6 % of a core with dask's defaults and 1.3 %
#: with the event loop's tick every second instead of every 20 ms and no profiler; the
#: client process (scheduler and nannies) 8.6 % and 3.7 %. The tick only watches for a
#: blocked event loop (a warning past ``distributed.admin.tick.limit``, 3 s), which a
#: tick every second still sees.
_TICK = {"distributed.admin.tick.interval": "1s"}
#: With per-job limits every job runs in a child process of its worker
#: (:mod:`sweep._limits`), where the worker's statistical profiler (a sample every 10 ms)
#: cannot see it: it only samples the thread that waits for the child.
_NO_PROFILE = {"distributed.worker.profile.enabled": False}


class _ClosingHeartbeat(logging.Filter):
    """Drops a worker's "Failed to communicate with scheduler during heartbeat." record
    once the worker is closing.

    A heartbeat in flight when a worker closes its connections fails, and distributed logs
    that at ERROR with a traceback (dask/distributed#5371): at the end of a finished sweep,
    now and then, on a fast machine. A heartbeat that fails while the worker runs (the
    scheduler gone) is still shown.
    """

    MESSAGE = "Failed to communicate with scheduler during heartbeat"
    CLOSING = (Status.closing, Status.closed, Status.closing_gracefully)

    def __init__(self, worker) -> None:
        super().__init__()
        self.worker = worker

    def filter(self, record: logging.LogRecord) -> bool:
        closing = getattr(self.worker, "status", None) in self.CLOSING
        return not (closing and record.getMessage().startswith(self.MESSAGE))


class _QuietClose(WorkerPlugin):
    """Installs :class:`_ClosingHeartbeat` in each worker of a cluster started here."""

    name = "sweep-quiet-close"

    def setup(self, worker) -> None:
        log = logging.getLogger("distributed.worker")
        if not any(isinstance(f, _ClosingHeartbeat) for f in log.filters):
            log.addFilter(_ClosingHeartbeat(worker))


def _connect(workers, scheduler, cluster, client, started, job_threads=1) -> Iterator[Client]:
    if client is not None:
        yield client
    elif scheduler is not None:
        with Client(scheduler) as own:
            yield own
    elif cluster is not None:
        with make_jobqueue_cluster(cluster, started) as jq, Client(jq) as own:
            own.register_plugin(_QuietClose())
            yield own
    else:
        n = default_workers() if workers is None else workers
        try:
            local = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                env={THREADS_ENV: str(max(int(job_threads), 1))},
            )
        except RuntimeError as exc:  # "Nanny failed to start.": a worker died on start
            cause = exc.__cause__ or exc
            raise SweepError(
                f"could not start {n} local dask worker(s): {type(cause).__name__}: {cause}"
                " (the worker log above says why)"
            ) from exc
        with local, Client(local) as own:
            own.register_plugin(_QuietClose())
            yield own
