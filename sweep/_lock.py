"""A lock file next to a store, against two sweeps writing one store at once.

The lock is a file ``<store>.lock`` created exclusively (``O_CREAT | O_EXCL``)
holding the owner's host, pid and process start time. A lock whose owner is
gone (same host, and the pid is dead, a zombie or a different process) is stale
and taken over, so a client killed with SIGKILL never blocks its own rerun.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import time
from pathlib import Path
from types import TracebackType

import psutil

from ._errors import StoreLockedError

__all__ = ["StoreLock", "lock_path"]

logger = logging.getLogger(__name__)

_VANISHED: dict[str, object] = {"vanished": True}  # the lock was released while we looked


def lock_path(store: Path) -> Path:
    """Path of the lock file of ``store``."""
    return store.with_name(store.name + ".lock")


def _process_start(pid: int) -> float | None:
    try:
        proc = psutil.Process(pid)
        if proc.status() == psutil.STATUS_ZOMBIE:
            return None
        return proc.create_time()
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        return None


def _owner() -> dict[str, object]:
    pid = os.getpid()
    return {
        "host": socket.gethostname(),
        "pid": pid,
        "start": _process_start(pid),
        "since": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _is_stale(owner: dict[str, object]) -> bool:
    if not owner:
        return True  # vanished, or unreadable and old
    if owner.get("host") != socket.gethostname():
        return False  # cannot tell: a process on another host may hold it
    pid = owner.get("pid")
    if not isinstance(pid, int):
        return True
    start = _process_start(pid)
    if start is None:
        return True
    recorded = owner.get("start")
    return isinstance(recorded, float) and abs(recorded - start) > 1.0


class StoreLock:
    """Context manager holding the lock of one store.

    Parameters
    ----------
    store : pathlib.Path
        The store the lock protects (it need not exist yet).

    Raises
    ------
    StoreLockedError
        On entry, if a live process (or one on another host) holds the lock.
    """

    def __init__(self, store: Path) -> None:
        self.path = lock_path(Path(store))
        self._held = False

    def acquire(self) -> None:
        """Take the lock, replacing a stale one."""
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self._read()
                if owner is _VANISHED:
                    continue
                if owner is None:
                    raise StoreLockedError(
                        f"store {self.path.with_suffix('')} is being locked by another process"
                    ) from None
                if not _is_stale(owner):
                    raise StoreLockedError(
                        f"store {self.path.with_suffix('')} is in use by pid {owner.get('pid')} "
                        f"on {owner.get('host')} since {owner.get('since')}; if that sweep is "
                        f"no longer running, delete {self.path}"
                    ) from None
                logger.warning("removing stale lock %s (owner %s)", self.path, owner)
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as f:
                json.dump(_owner(), f)
            self._held = True
            return
        raise StoreLockedError(f"could not take the lock {self.path}")

    def _read(self) -> dict[str, object] | None:
        """The owner record; ``{}`` if unreadable and old, None if being written now."""
        try:
            owner = json.loads(self.path.read_text())
        except FileNotFoundError:
            return _VANISHED
        except (OSError, ValueError):
            # A half-written lock: its writer died between create and write
            # (or is writing right now); give a live writer a moment.
            time.sleep(0.2)
            try:
                owner = json.loads(self.path.read_text())
            except FileNotFoundError:
                return _VANISHED
            except (OSError, ValueError):
                try:
                    fresh = time.time() - self.path.stat().st_mtime < 5
                except FileNotFoundError:
                    return _VANISHED
                return None if fresh else {}
        return owner if isinstance(owner, dict) else {}

    def release(self) -> None:
        """Release the lock (if held)."""
        if self._held:
            self.path.unlink(missing_ok=True)
            self._held = False

    def __enter__(self) -> StoreLock:
        self.acquire()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()
