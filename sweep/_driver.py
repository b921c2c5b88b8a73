"""The sweep driver: submit jobs with a bounded window, stream results into the store."""

from __future__ import annotations

import array
import dataclasses
import datetime as dt
import functools
import itertools
import logging
import os
import queue
import socket
import time
import uuid
from collections import Counter, deque
from collections.abc import Callable, Mapping, Sequence
from contextlib import ExitStack, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from distributed import Client, Future, KilledWorker

from ._cluster import Placement, check_placement, connect, dashboard_link, default_workers
from ._errors import SweepError, SweepInterrupted
from ._integrity import IntegrityReport, verify_store
from ._interrupt import Interrupts, children_ignore_sigint
from ._layout import ResultSchema, bytes_per_job, choose_chunks, make_schema
from ._limits import JobLimits
from ._lock import StoreLock
from ._manifest import refresh_masks, snapshot, write_manifest
from ._planning import check_plannable
from ._prepare import prepare_store
from ._progress import ProgressHook
from ._repair import Reopened, input_digests
from ._space import ParameterSpace
from ._store import store_array, store_path, write_run
from ._threads import local_layout
from ._worker import format_error, run_batch
from ._writer import StoreWriter

__all__ = ["SweepResult", "run_sweep"]

logger = logging.getLogger(__name__)
#: The dashboard address is logged here (INFO), so that a CLI can show it and nothing else.
dashboard_logger = logging.getLogger("sweep.dashboard")

#: Auto batching aims at tasks of this many seconds of compute, at most this many jobs.
TARGET_TASK_SECONDS = 0.2
MAX_BATCH = 256
_MAX_ERRORS_KEPT = 20
#: A local cluster without a worker for this long has lost them for good (its nannies
#: restart a dead worker within seconds): the sweep stops instead of waiting forever.
#: Batch and external clusters wait, since their workers may still be queued.
LOCAL_WORKER_GRACE = 60.0


@dataclass(frozen=True)
class SweepResult:
    """What a :func:`run_sweep` call did.

    Attributes
    ----------
    store : pathlib.Path
        The store.
    total : int
        Jobs in the space.
    done, failed : int
        Jobs done, and jobs failed, in the store at the end.
    skipped : int
        Jobs already done before this run (not recomputed).
    computed : int
        Jobs run by this call.
    wall_seconds : float
        Duration of the call (s).
    errors : tuple of (dict, str)
        Labels and message of the first failures of this run.
    dashboard : str or None
        Dask dashboard address, if there was one.
    repaired : int
        Jobs marked done or failed whose chunks were missing, unreadable or never
        written (:func:`sweep._integrity.verify_store`), run again by this call.
    """

    store: Path
    total: int
    done: int
    failed: int
    skipped: int
    computed: int
    wall_seconds: float
    errors: tuple[tuple[dict[str, Any], str], ...] = ()
    dashboard: str | None = None
    repaired: int = 0

    @property
    def ok(self) -> bool:
        """True when every job is done (none failed)."""
        return self.failed == 0 and self.done == self.total

    def summary(self) -> str:
        """One line: done / failed / total, computed and skipped, wall time."""
        repaired = (
            f"; {self.repaired} of them were done but damaged in the store" if self.repaired else ""
        )
        return (
            f"{self.done}/{self.total} jobs done, {self.failed} failed "
            f"({self.computed} computed, {self.skipped} already done{repaired}) "
            f"in {self.wall_seconds:.1f} s -> {self.store}"
        )


def _infra_error(exc: BaseException) -> str:
    if isinstance(exc, KilledWorker):
        return (
            "KilledWorker: every worker that ran this job died "
            "(the job may crash its worker or exhaust its memory)"
        )
    return format_error(exc)


class _Dispatcher:
    """Keeps a bounded number of tasks in flight and feeds results to the writer."""

    def __init__(
        self,
        client: Client,
        space: ParameterSpace,
        job_fn: Callable,
        schema: ResultSchema,
        writer: StoreWriter,
        todo: np.ndarray,
        *,
        max_in_flight: int | None,
        batch_size: int | None,
        retries: int,
        flush_interval: float,
        progress: ProgressHook | None,
        limits: JobLimits | None = None,
        placement: Placement | None = None,
        interrupts: Interrupts | None = None,
    ) -> None:
        self.client, self.space, self.job_fn, self.schema = client, space, job_fn, schema
        self.placement, self.interrupts = placement, interrupts
        self.writer, self.todo = writer, todo
        self.max_in_flight, self.batch_size, self.retries = max_in_flight, batch_size, retries
        self.flush_interval, self.progress, self.limits = flush_interval, progress, limits
        self._queue: queue.SimpleQueue[Future | None] = queue.SimpleQueue()
        if interrupts is not None:  # a signal wakes the loop (None: no future)
            interrupts.on_signal(lambda: self._queue.put(None))
        self._inflight: dict[Future, list[int]] = {}
        self._next = map(int, todo)
        self._remaining = len(todo)
        self._token = uuid.uuid4().hex[:8]
        self._recent: deque[float] = deque(maxlen=256)
        # batch jobs take a while to start: say so only after a minute without workers
        self._nthreads, self._nthreads_at, self._warned_at = 1, -np.inf, time.monotonic()
        self._workers_seen_at = time.monotonic()
        self.computed = self.failed = 0
        self.errors: list[tuple[dict[str, Any], str]] = []
        self.job_seconds = array.array("d")
        self.workers: Counter[str] = Counter()
        self.batches: Counter[int] = Counter()

    def _threads(self) -> int:
        now = time.monotonic()
        if now - self._nthreads_at > 5.0:
            total = sum(self.client.nthreads().values())
            if total:
                self._workers_seen_at = now
            elif self._local and now - self._workers_seen_at > LOCAL_WORKER_GRACE:
                raise SweepError(
                    f"the local cluster has had no worker for {now - self._workers_seen_at:.0f} s:"
                    " its workers died and could not be restarted (the worker log above says"
                    " why); the store keeps every finished job, rerun to resume"
                )
            if total == 0 and now - self._warned_at > 60.0:
                logger.warning(
                    "no workers connected to %s; waiting for some", self.client.scheduler.address
                )
                self._warned_at = now
            self._nthreads, self._nthreads_at = max(total, 1), now
        return self._nthreads

    @property
    def _local(self) -> bool:
        return self.placement is not None and self.placement.kind == "local"

    def _window(self) -> int:
        return self.max_in_flight or max(8, 4 * self._threads())

    def _batch(self) -> int:
        if self.batch_size is not None:
            return self.batch_size
        if not self._recent:
            return 1
        size = int(TARGET_TASK_SECONDS / max(float(np.median(self._recent)), 1e-6))
        tail = self._remaining // (2 * self._threads())  # keep the last tasks small
        return max(1, min(size, MAX_BATCH, tail))

    def _submit(self) -> None:
        while len(self._inflight) < self._window():
            flats = list(itertools.islice(self._next, self._batch()))
            if not flats:
                return
            self._remaining -= len(flats)
            jobs = [(f, job.params, job.seed) for f in flats for job in (self.space.job(f),)]
            future = self.client.submit(
                run_batch,
                self.job_fn,
                self.schema,
                jobs,
                self.limits,
                key=f"sweep-{self._token}-{flats[0]}",
                pure=False,
                retries=self.retries,
            )
            self._inflight[future] = flats
            self.batches[len(flats)] += 1
            future.add_done_callback(self._queue.put)

    def _record(self, flat: int, arrays: Any, error: str | None, seconds: float | None) -> None:
        index = self.space.unravel(flat)
        error = self.writer.record(index, arrays, error)
        self.computed += 1
        if seconds is not None:
            self.job_seconds.append(seconds)
            self._recent.append(seconds)
        if error is not None:
            self.failed += 1
            if len(self.errors) < _MAX_ERRORS_KEPT:
                self.errors.append((self.space.job(index).labels, error))
            logger.debug("job %s failed: %s", index, error)

    def _results(self, finished: Sequence[Future]) -> list[Any]:
        """Results of finished tasks (one round trip), or the exception a task raised."""
        if any(f.status == "cancelled" for f in finished):
            raise SweepError("jobs were cancelled: the connection to the scheduler was lost")
        ok = [f for f in finished if f.status == "finished"]
        try:
            values = dict(zip(ok, self.client.gather(ok), strict=True))
            return [values[f] if f in values else f.exception() for f in finished]
        except Exception:  # a result was lost meanwhile: fetch one by one
            results: list[Any] = []
            for f in finished:
                try:
                    results.append(f.result())
                except Exception as exc:
                    results.append(exc)
            return results

    def _collect(self, finished: Sequence[Future], flats: Sequence[list[int]]) -> None:
        for result, batch in zip(self._results(finished), flats, strict=True):
            if isinstance(result, BaseException):  # the task failed, e.g. its workers kept dying
                message = _infra_error(result)
                for flat in batch:
                    self._record(flat, None, message, None)
                continue
            outcomes, worker = result
            self.workers[worker] += len(outcomes)
            for flat, arrays, error, seconds in outcomes:
                self._record(flat, arrays, error, seconds)

    def _report(self) -> None:
        if self.progress is not None:
            self.progress(self.writer.n_done, self.failed, self.space.size)

    def run(self) -> None:
        self._report()
        self._submit()
        last_flush = time.monotonic()
        while self._inflight:
            try:
                finished = [self._queue.get(timeout=1.0)]
            except queue.Empty:
                finished = []
                self._threads()  # notices (and reports) a cluster without workers
            while True:
                try:
                    finished.append(self._queue.get_nowait())
                except queue.Empty:
                    break
            # None: a signal woke the loop (the dispatcher's check below acts on it)
            ready = [f for f in finished if f is not None and f in self._inflight]
            if self.placement is not None:
                self.placement.observe()
            if ready:
                flats = [self._inflight.pop(f) for f in ready]
                self._submit()  # refill first: keep the workers busy
                self._collect(ready, flats)
                self._report()
            due = time.monotonic() - last_flush >= self.flush_interval
            if self.writer.has_complete_chunks or (due and self.writer.dirty):
                self.writer.flush()
                last_flush = time.monotonic()
            if self.interrupts is not None:  # stop here: the results so far are recorded
                self.interrupts.check()


def _run_record(
    status: str,
    started: str,
    scheduler: str | None,
    d: _Dispatcher | None,
    wall: float,
    writer: StoreWriter,
    check: IntegrityReport,
    placement: Placement | None = None,
    rebuilt: Sequence[str] = (),
) -> dict[str, Any]:
    record: dict[str, Any] = {
        "status": status,
        "started": started,
        "finished": dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
        if status != "running"
        else None,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "scheduler": scheduler,
        "placement": placement.describe() if placement is not None else None,
        "wall_seconds": round(wall, 3),
        "done_in_store": writer.n_done,
        "failed_in_store": writer.n_failed,
        "flush_seconds": round(writer.flush_seconds, 3),
        "n_flushes": writer.n_flushes,
        "verified_chunks": check.chunks_read,
        "verify_seconds": round(check.seconds, 3),
        "bad_chunks": list(check.bad_chunks[:_MAX_ERRORS_KEPT]),
        "repaired": check.n_damaged,
        "rebuilt_metadata": list(rebuilt),
    }
    if d is not None:
        seconds = np.asarray(d.job_seconds)
        record.update(
            computed=d.computed,
            failed=d.failed,
            workers=dict(d.workers),
            batch_sizes={str(k): v for k, v in sorted(d.batches.items())},
            job_seconds_total=float(seconds.sum()),
            job_seconds_median=float(np.median(seconds)) if seconds.size else None,
            job_seconds_max=float(seconds.max()) if seconds.size else None,
            limits=dataclasses.asdict(d.limits) if d.limits is not None else None,
        )
    return record


def _verified(path: Path, group: Any, reopened: Reopened) -> IntegrityReport:
    """Verify the data chunks, write the verified masks back, then the manifest."""
    check = verify_store(path, derive=not reopened.masks_trusted)
    for rel in check.unreadable:  # their jobs are recomputed; zarr rewrites them whole
        (path / rel).unlink(missing_ok=True)
    if not check.ok:
        for name, mask in (("failed", check.failed), ("done", check.done)):
            store_array(group, name).with_config({"write_empty_chunks": True})[...] = mask
    write_manifest(
        path,
        snapshot(
            path,
            chunks=reopened.chunks,
            arrays=reopened.arrays,
            coordinates=reopened.coordinates,
        ),
    )
    return check


def _dispatch(
    space: ParameterSpace,
    job_fn: Callable,
    path: Path,
    schema: ResultSchema,
    writer: StoreWriter,
    check: IntegrityReport,
    todo: np.ndarray,
    interrupts: Interrupts,
    *,
    started: str,
    start: float,
    workers: int | None,
    scheduler: str | None,
    cluster: Mapping[str, Any] | None,
    client: Client | None,
    progress: ProgressHook | None,
    max_in_flight: int | None,
    batch_size: int | None,
    retries: int,
    flush_interval: float,
    limits: JobLimits | None,
    repairs: Sequence[str] = (),
) -> tuple[_Dispatcher | None, str | None]:
    """Start (or join) the workers and run ``todo``; the run record says how it ended."""
    status, index, address, link = "interrupted", None, None, None
    placement: Placement | None = None
    dispatcher: _Dispatcher | None = None
    n_workers, threads = workers, 1
    local = scheduler is None and cluster is None and client is None
    if local:
        # fewer jobs than cores: a worker per job, the idle cores its threads
        cores = default_workers() if workers is None else workers
        n_workers, threads = local_layout(cores, len(todo))
    try:
        with ExitStack() as stack:
            # the local workers and their job processes ignore a terminal's Ctrl-C
            with children_ignore_sigint() if local else nullcontext():
                live = stack.enter_context(
                    connect(
                        workers=n_workers,
                        scheduler=scheduler,
                        cluster=cluster,
                        client=client,
                        profile=limits is None,  # limited jobs run in children it cannot see
                        job_threads=threads,
                    )
                )
            interrupts.check()  # a signal while the workers started: stop before any job
            link, address = dashboard_link(live), live.scheduler.address
            placement = Placement(live)
            placement.threads_per_job = threads
            dashboard_logger.info("dask dashboard: %s", link or "unavailable (bokeh not installed)")
            index = write_run(
                path,
                _run_record(
                    "running", started, address, None, 0.0, writer, check, placement, repairs
                ),
            )
            dispatcher = _Dispatcher(
                live,
                space,
                job_fn,
                schema,
                writer,
                todo,
                max_in_flight=max_in_flight,
                batch_size=batch_size,
                retries=retries,
                flush_interval=flush_interval,
                progress=progress,
                limits=limits,
                placement=placement,
                interrupts=interrupts,
            )
            dispatcher.run()
            placement.observe()
            status = "finished"
    finally:
        writer.flush()
        if index is not None:
            record = _run_record(
                status,
                started,
                address,
                dispatcher,
                time.perf_counter() - start,
                writer,
                check,
                placement,
                repairs,
            )
            write_run(path, record, index)
        if progress is not None and hasattr(progress, "close"):
            progress.close()
    return dispatcher, link


def run_sweep(
    space: ParameterSpace,
    job_fn: Callable[[dict[str, Any], np.random.SeedSequence], Any],
    store: str | os.PathLike[str],
    template: xr.Dataset,
    *,
    attrs: Mapping[str, Any] | None = None,
    fingerprint: str | None = None,
    depends_on: Mapping[str, Sequence[str]] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    cluster: Mapping[str, Any] | None = None,
    client: Client | None = None,
    overwrite: bool = False,
    progress: ProgressHook | None = None,
    max_in_flight: int | None = None,
    batch_size: int | None = None,
    retries: int = 2,
    flush_interval: float = 5.0,
    jobs_per_chunk: int | None = None,
    limits: JobLimits | None = None,
    inputs: Sequence[str | os.PathLike[str]] = (),
) -> SweepResult:
    """Run every job of a parameter space not yet done, streaming results into a Zarr store.

    Parameters
    ----------
    space : ParameterSpace
        The jobs.
    job_fn : callable
        ``job_fn(params, seed) -> xarray.Dataset`` matching ``template``; ``params``
        maps axis names to values, ``seed`` is the job's
        :class:`numpy.random.SeedSequence`. Runs on the workers, so it must be
        picklable (a module-level function or a :func:`functools.partial` of one)
        and importable there. It must be a pure function of its arguments.
    store : path
        Local path of the Zarr store (created if missing, resumed if it holds
        this sweep).
    template : xarray.Dataset
        One job's result: variables with their own dims, dtypes, attrs; coords.
    attrs : mapping, optional
        Dataset attributes (e.g. the config text); keys ``sweep_*`` are reserved.
    fingerprint : str, optional
        Identity of the caller's configuration; a store made with another one
        is refused. The engine adds the identity of the space and template.
    depends_on : mapping, optional
        ``{variable: space dims}`` for variables that depend on fewer dims.
    workers, scheduler, cluster, client
        Where to run (at most one): a ``LocalCluster`` of ``workers``
        single-threaded processes (default: one per core), the scheduler at
        address ``scheduler``, a dask-jobqueue ``cluster`` spec, or a ``client``.
        With fewer jobs to run than ``workers``, the ``LocalCluster`` has one worker
        per job and each job ``workers // jobs`` threads for its own, bitwise-safe
        thread pools (:func:`sweep.job_threads`; BLAS stays on one thread).
    overwrite : bool, optional
        Restart the store from scratch.
    progress : callable, optional
        ``progress(done, failed, total)`` hook (e.g. :class:`TqdmProgress`).
    max_in_flight : int, optional
        Tasks submitted at once; default four per worker thread (at least 8).
    batch_size : int, optional
        Jobs per task; default: adaptive, aiming at tasks of 0.2 s of compute.
    retries : int, optional
        Retries of a task whose execution raised outside the job (tasks lost
        with their worker are rescheduled by dask regardless).
    flush_interval : float, optional
        Longest time results stay in memory only (s); chunks whose jobs are all
        finished are written at once.
    jobs_per_chunk : int, optional
        Jobs per store chunk (default: ~1 MiB per chunk of the largest variable).
        Ignored when resuming: the store keeps its chunks.
    limits : JobLimits, optional
        Wall time and memory of one job, enforced on the workers: each job then runs
        in a child process of its worker thread, killed past a limit; the job is
        recorded failed (its message names the limit) and the sweep goes on. The
        workers the sweep starts then run without dask's profiler, which cannot see
        into the children (:func:`sweep._cluster.connect`).
    inputs : sequence of path, optional
        Files the jobs read (a data table, a model file). Their SHA-256 digests are
        recorded in the store (root attribute ``sweep_inputs``, ``{path: digest}`` as
        JSON); a resume with one of them edited is refused (:class:`InputChangedError`).

    Returns
    -------
    SweepResult
        Counts of done and failed jobs; ``result.ok`` is False if any failed.

    Raises
    ------
    StoreMismatchError
        If ``store`` holds another sweep (different fingerprint), was written from
        other input files (:class:`InputChangedError`) or is damaged beyond repair
        (:class:`StoreDamagedError`), and not ``overwrite``; or is not a sweep store.
    StoreLockedError
        If another live process is running a sweep on ``store``.
    TemplateError
        If the template does not fit the space.
    SpaceTooLargeError
        If the space has more jobs or random draws than one client plans
        (:func:`sweep.check_plannable`); nothing is written.
    """
    start = time.perf_counter()
    started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    if not isinstance(space, ParameterSpace):
        raise TypeError(f"space must be a ParameterSpace, got {type(space).__name__}")
    if not callable(job_fn):
        raise TypeError("job_fn must be callable")
    if limits is not None and not isinstance(limits, JobLimits):
        raise TypeError(f"limits must be a sweep.JobLimits, got {type(limits).__name__}")
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise ValueError(f"batch_size must be a positive integer, got {batch_size!r}")
    check_placement(workers=workers, scheduler=scheduler, cluster=cluster, client=client)
    check_plannable(space)
    path = store_path(store)
    schema = make_schema(template, space.dims, depends_on)
    chunks = choose_chunks(space.shape, bytes_per_job(schema), jobs_per_chunk)
    writer: StoreWriter | None = None
    try:
        with StoreLock(path), Interrupts() as interrupts:
            group, reopened = prepare_store(
                path,
                space,
                schema,
                template,
                chunks,
                attrs=attrs or {},
                config_fingerprint=fingerprint,
                overwrite=overwrite,
                inputs=input_digests(inputs),
            )
            chunks = tuple(store_array(group, "done").chunks)
            check = _verified(path, group, reopened)
            writer = StoreWriter(
                group,
                space.dims,
                space.shape,
                chunks,
                schema,
                masks=(check.done, check.failed),
                on_flush=functools.partial(refresh_masks, path),
            )
            todo = np.flatnonzero(~writer.done.ravel())
            skipped = space.size - len(todo)
            logger.info(
                "sweep %s: %d jobs, %d already done, %d to run (%d of them damaged in the store)",
                path,
                space.size,
                skipped,
                len(todo),
                check.n_damaged,
            )
            dispatcher, link = None, None
            if not len(todo) and progress is not None:
                progress(writer.n_done, 0, space.size)
                if hasattr(progress, "close"):
                    progress.close()
            interrupts.check()  # a signal while the store was opened: stop before any worker
            if len(todo):
                dispatcher, link = _dispatch(
                    space,
                    job_fn,
                    path,
                    schema,
                    writer,
                    check,
                    todo,
                    interrupts,
                    started=started,
                    start=start,
                    workers=workers,
                    scheduler=scheduler,
                    cluster=cluster,
                    client=client,
                    progress=progress,
                    max_in_flight=max_in_flight,
                    batch_size=batch_size,
                    retries=retries,
                    flush_interval=flush_interval,
                    limits=limits,
                    repairs=reopened.repairs,
                )
    except KeyboardInterrupt:
        if writer is None:
            raise
        raise SweepInterrupted(path, writer.n_done, writer.n_failed, space.size) from None
    result = SweepResult(
        store=path,
        total=space.size,
        done=writer.n_done,
        failed=writer.n_failed,
        skipped=skipped,
        computed=dispatcher.computed if dispatcher else 0,
        wall_seconds=time.perf_counter() - start,
        errors=tuple(dispatcher.errors) if dispatcher else (),
        dashboard=link,
        repaired=check.n_damaged,
    )
    (logger.warning if result.failed else logger.info)("sweep %s", result.summary())
    return result
