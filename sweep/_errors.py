"""Exceptions raised by the sweep engine."""

from __future__ import annotations

import os

__all__ = [
    "DifferentSweepError",
    "InputChangedError",
    "JobFailed",
    "StoreLockedError",
    "StoreDamagedError",
    "StoreMismatchError",
    "SweepError",
    "SweepInterrupted",
    "TemplateError",
]


class SweepError(Exception):
    """Base class of the errors raised by :mod:`sweep`."""


class StoreMismatchError(SweepError):
    """An existing store belongs to a different sweep (or is not a sweep store).

    Raised instead of resuming, so that results of two configurations never mix.
    Rerun with ``overwrite=True`` to restart the store, or choose another path.
    """


class DifferentSweepError(StoreMismatchError):
    """The store is a sweep store of another sweep (its config or parameter space differ).

    Attributes
    ----------
    store : str
        The store's path.
    why : str
        What differs (short), for callers that phrase their own message (a CLI names its
        ``--overwrite`` flag where the library says ``overwrite=True``).
    """

    def __init__(self, store: str, why: str) -> None:
        self.store, self.why = str(store), why
        super().__init__(
            f"store {store} holds a different sweep ({why}); rerun with overwrite=True "
            "to restart it, or choose another store"
        )

    def __reduce__(self):
        return type(self), (self.store, self.why)


class InputChangedError(StoreMismatchError):
    """A file the sweep reads differs from the one its store was written with.

    Attributes
    ----------
    path : str
        The file, as the sweep names it.
    why : str
        What is wrong with it, e.g. ``"was edited since the store ... was written"``.
    """

    def __init__(self, path: str, why: str) -> None:
        self.path, self.why = str(path), why
        super().__init__(
            f"{path} {why}; rerun with overwrite=True to restart the store, or restore it"
        )

    def __reduce__(self):
        return type(self), (self.path, self.why)


class StoreDamagedError(StoreMismatchError):
    """A store's metadata is damaged beyond what can be rebuilt from the sweep's definition.

    Raised before anything is written: the store is left as it was.
    """


class StoreLockedError(SweepError):
    """Another live sweep process holds the lock of the store."""


class TemplateError(SweepError, ValueError):
    """A result template, or a job's result, does not fit the sweep's layout."""


class JobFailed(SweepError):
    """Raised by a job that failed but has results worth keeping (e.g. what it computed
    before its simulation diverged).

    The job is recorded as failed, with ``error``'s type and message in ``error``; the
    variables of ``result`` are written too, so a failed job's cells hold what it did
    compute (the rest of its template's fill values).

    Parameters
    ----------
    result : xarray.Dataset or mapping
        The job's result, matching the template like a successful one.
    error : BaseException
        What went wrong.
    """

    def __init__(self, result, error: BaseException) -> None:
        super().__init__(str(error))
        self.result = result
        self.error = error


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by SIGINT (Ctrl-C) once the results so far were written: the store
    is resumable, a rerun computes the rest.

    Attributes
    ----------
    store : str
        The store's path.
    done, failed, total : int
        Jobs done and jobs failed in the store, and jobs in the space.
    """

    def __init__(self, store: str | os.PathLike[str], done: int, failed: int, total: int) -> None:
        self.store, self.done, self.failed, self.total = str(store), done, failed, total
        super().__init__(
            f"sweep {store} interrupted with {done} of {total} jobs done ({failed} failed), "
            "all kept: rerun to resume"
        )

    def __reduce__(self):
        return type(self), (self.store, self.done, self.failed, self.total)
