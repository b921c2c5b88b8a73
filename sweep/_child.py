"""The child process of :mod:`sweep._limits`: runs the jobs its worker thread sends.

Started as ``python -m sweep._child JOB_FD RESULT_FD PARENT_PID``. Reads pickled
``(job_fn, schema, params, seed)`` from ``JOB_FD``, answers ``b"started"`` once the
job is unpickled, then the pickled ``(arrays, error)``; exits at end of input, or
when its parent (the worker) is gone.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
import time
from multiprocessing.connection import Connection

import cloudpickle
from threadpoolctl import threadpool_limits

from ._worker import format_error, run_one


def _exit_with_parent(parent: int) -> None:
    """A job of a dead worker must not run on: exit as soon as the parent is gone."""
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(3)


def _die_with_parent(parent: int) -> None:
    """Have Linux SIGKILL this process when the worker thread that started it ends.

    The watchdog thread of :func:`_exit_with_parent` cannot run while a job holds the
    GIL: a LAPACK call through scipy (a 7-minute ``dgeev``) ran on for minutes after its
    worker was killed. ``PR_SET_PDEATHSIG`` needs no GIL; the watchdog stays for other
    systems.
    """
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return
    if os.getppid() != parent:  # the parent died before the signal was asked for
        os._exit(3)


def main(job_fd: int, result_fd: int, parent: int) -> None:
    """Serve jobs until the input ends."""
    jobs = Connection(job_fd, writable=False)
    results = Connection(result_fd, readable=False)
    _die_with_parent(parent)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    with threadpool_limits(limits=1):
        while True:
            try:
                payload = jobs.recv_bytes()
            except EOFError:
                return
            try:
                job_fn, schema, params, seed = cloudpickle.loads(payload)
            except Exception as exc:  # e.g. the job's module does not import here
                job_fn, error = None, format_error(exc)
            results.send_bytes(b"started")  # the job's clock starts now
            outcome = (None, error) if job_fn is None else run_one(job_fn, schema, params, seed)
            results.send_bytes(pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
