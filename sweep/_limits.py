"""Per-job limits: wall time and resident memory, enforced by running jobs in a child process.

With :class:`JobLimits`, each worker thread keeps one child Python process
(:mod:`sweep._child`) and runs its jobs there, one at a time: the job and its
result travel through pipes, the thread waits for the result and meanwhile
watches the child's wall time and resident set size (every
:data:`POLL_SECONDS`). A job past a limit is stopped by killing the child
(SIGKILL: the computation and its memory are gone at once), recorded as failed
with a message naming the limit, and a fresh child takes the next job. The
child keeps its module-level caches between jobs, so only the first job of a
child pays for imports and per-process set-up.
"""

from __future__ import annotations

import atexit
import os
import pickle
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

import cloudpickle
import psutil

__all__ = ["JobLimits", "run_limited"]

#: How often the wall time and memory of a running job are checked (s).
POLL_SECONDS = 0.02
_local = threading.local()
_children: set[_Child] = set()
_children_lock = threading.Lock()


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


@dataclass(frozen=True)
class JobLimits:
    """Limits of one job on the worker; a job past one is stopped and recorded failed.

    Attributes
    ----------
    job_seconds : float or None
        Wall time of one job (s), counted from the moment its child process has it.
    job_memory : int or None
        Resident memory of the job's process (bytes).
    job_memory_fraction : float or None
        Resident memory as a fraction of the physical memory of the worker's host;
        with ``job_memory`` too, the smaller limit applies.
    names : tuple of (str, str)
        How error messages name the two limits (e.g. a config's keys).
    """

    job_seconds: float | None = None
    job_memory: int | None = None
    job_memory_fraction: float | None = None
    names: tuple[str, str] = ("job_seconds", "job_memory")

    def __post_init__(self) -> None:
        if self.job_seconds is not None and not self.job_seconds > 0:
            raise ValueError(f"job_seconds must be > 0, got {self.job_seconds!r}")
        if self.job_memory is not None and not self.job_memory > 0:
            raise ValueError(f"job_memory must be > 0 bytes, got {self.job_memory!r}")
        if self.job_memory_fraction is not None and not 0 < self.job_memory_fraction <= 1:
            raise ValueError(
                f"job_memory_fraction must be in (0, 1], got {self.job_memory_fraction!r}"
            )

    def memory_bytes(self) -> int | None:
        """The memory limit on this host (bytes), or None."""
        limits = [self.job_memory] if self.job_memory is not None else []
        if self.job_memory_fraction is not None:
            limits.append(int(self.job_memory_fraction * psutil.virtual_memory().total))
        return min(limits) if limits else None


class _Child:
    """One child process running jobs sent to it, one at a time."""

    def __init__(self) -> None:
        job_r, job_w = os.pipe()
        out_r, out_w = os.pipe()
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sweep._child", str(job_r), str(out_w), str(os.getpid())],
            pass_fds=(job_r, out_w),
            stdin=subprocess.DEVNULL,
            env=env,
        )
        os.close(job_r)
        os.close(out_w)
        self.send, self.recv = Connection(job_w, readable=False), Connection(out_r, writable=False)
        self.ps = psutil.Process(self.proc.pid)
        with _children_lock:
            _children.add(self)

    def close(self) -> None:
        """Kill the process (at once: it may be running away) and release its pipes."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.send.close()
        self.recv.close()
        with _children_lock:
            _children.discard(self)

    def run(self, payload: bytes, limits: JobLimits, memory: int | None) -> tuple[Any, str | None]:
        """``(arrays, None)`` or ``(None, message)``; kills the child past a limit."""
        self.send.send_bytes(payload)
        while not self.recv.poll(0.1):  # unpickling (first job: imports) is not the job's
            if self.proc.poll() is not None:
                raise EOFError
        if self.recv.recv_bytes() != b"started":
            raise EOFError
        start = time.perf_counter()
        peak = 0
        while not self.recv.poll(POLL_SECONDS):
            elapsed = time.perf_counter() - start
            if limits.job_seconds is not None and elapsed > limits.job_seconds:
                self.close()
                return None, (
                    f"JobLimitError: job stopped after {elapsed:.1f} s, past its limit "
                    f"{limits.names[0]} = {limits.job_seconds:g} s"
                )
            if memory is not None:
                try:
                    peak = max(peak, self.ps.memory_info().rss)
                except psutil.Error:
                    raise EOFError from None
                if peak > memory:
                    self.close()
                    return None, (
                        f"JobLimitError: job stopped at {_gib(peak)} of resident memory, past "
                        f"its limit {limits.names[1]} = {_gib(memory)}"
                    )
        return pickle.loads(self.recv.recv_bytes())


def _died(child: _Child) -> str:
    child.close()
    code = child.proc.returncode
    how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
    return (
        f"JobProcessError: the job's process died ({how}); "
        "the job may crash its interpreter or have been killed for its memory"
    )


def run_limited(job_fn: Any, schema: Any, params: Any, seed: Any, limits: JobLimits):
    """Run one job in this thread's child process under ``limits``.

    Returns
    -------
    arrays : dict or None
        The job's arrays (checked against ``schema``), None if it failed.
    error : str or None
        Why it failed (the job raised, ran past a limit, or its process died).
    """
    child = getattr(_local, "child", None)
    if child is None or child.proc.poll() is not None:
        child = _local.child = _Child()
    payload = cloudpickle.dumps((job_fn, schema, params, seed))
    try:
        result = child.run(payload, limits, limits.memory_bytes())
    except (EOFError, OSError):
        _local.child = None
        return None, _died(child)
    if child.proc.poll() is not None or child.send.closed:
        _local.child = None
    return result


@atexit.register
def _close_all() -> None:
    with _children_lock:
        children = list(_children)
    for child in children:
        child.close()
