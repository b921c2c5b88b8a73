"""Exceptions raised by the sweep engine."""

from __future__ import annotations

__all__ = ["StoreLockedError", "StoreMismatchError", "SweepError", "TemplateError"]


class SweepError(Exception):
    """Base class of the errors raised by :mod:`sweep`."""


class StoreMismatchError(SweepError):
    """An existing store belongs to a different sweep (or is not a sweep store).

    Raised instead of resuming, so that results of two configurations never mix.
    Rerun with ``overwrite=True`` to restart the store, or choose another path.
    """


class StoreLockedError(SweepError):
    """Another live sweep process holds the lock of the store."""


class TemplateError(SweepError, ValueError):
    """A result template, or a job's result, does not fit the sweep's layout."""
