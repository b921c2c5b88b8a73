"""Interrupts of a running sweep: SIGINT and SIGTERM noted, acted on at the driver's safe points.

Python's default SIGINT handler raises :class:`KeyboardInterrupt` in whatever the main
thread runs at that moment. In a sweep's client that is often a finalizer (a dask
``Future.__del__``, a ``weakref.finalize`` callback), where Python prints "Exception
ignored" and drops the exception: the sweep ran on to the end and exited 0. Raised while
a ``LocalCluster`` starts, it left the cluster half-made, closed at exit with an
``AssertionError`` traceback. And a Ctrl-C in a terminal reaches the whole process group:
every worker process and job process printed its own ``KeyboardInterrupt`` traceback.

So while a sweep runs, :class:`Interrupts` only notes a signal (and wakes the driver);
:meth:`Interrupts.check` raises at the points where stopping is safe (no store write half
done, no cluster half started); later signals, while the sweep winds down, are noted and
ignored. Processes started inside :func:`children_ignore_sigint` (the local cluster's
workers, and the job processes they start) inherit SIGINT blocked: a terminal's Ctrl-C
stops the client, which stops them.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from multiprocessing import resource_tracker
from types import FrameType

__all__ = ["Interrupts", "children_ignore_sigint"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupts:
    """Context manager: SIGINT and SIGTERM, while inside, are noted instead of raised.

    Outside the main thread (where Python delivers no signals) it does nothing.

    Attributes
    ----------
    received : list of int
        The signals received, in order.
    """

    def __init__(self) -> None:
        self.received: list[int] = []
        self._wake: list[Callable[[], None]] = []
        self._previous: dict[int, object] = {}

    def __enter__(self) -> Interrupts:
        if threading.current_thread() is threading.main_thread():
            for signum in _SIGNALS:
                self._previous[signum] = signal.signal(signum, self._note)
        return self

    def __exit__(self, *exc_info: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]
        self._previous.clear()

    def _note(self, signum: int, frame: FrameType | None) -> None:
        self.received.append(signum)
        for wake in self._wake:
            wake()  # must be reentrant: queue.SimpleQueue.put is

    def on_signal(self, wake: Callable[[], None]) -> None:
        """Call ``wake()`` (from the signal handler) whenever a signal arrives."""
        self._wake.append(wake)

    def check(self) -> None:
        """Raise for the first signal received, if any: :class:`KeyboardInterrupt` for
        SIGINT, :class:`SystemExit` (``128 + signum``) for SIGTERM."""
        if not self.received:
            return
        first = self.received[0]
        if first == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(128 + first)


@contextmanager
def children_ignore_sigint() -> Iterator[None]:
    """Block SIGINT in this thread while inside: threads started here, and the processes
    they start, inherit it blocked (a SIGINT meanwhile is delivered on exit).

    Used around starting a local cluster: its workers (and the workers its nannies start
    again later, from threads started here) and their job processes never see a
    terminal's Ctrl-C, which the client handles. multiprocessing's resource tracker is
    started first: starting it unblocks SIGINT in the thread that does.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    resource_tracker.ensure_running()
    before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)
