"""Progress reporting: the ``progress(done, failed, total)`` hook and a tqdm bar."""

from __future__ import annotations

from typing import Any, Protocol

__all__ = ["ProgressHook", "TqdmProgress"]


class ProgressHook(Protocol):
    """Called by :func:`sweep.run_sweep` at start and after every batch of results.

    ``done`` counts every job done in the store (including those done by earlier
    runs), ``failed`` the jobs that failed in this run, ``total`` all jobs. An
    optional ``close()`` method is called when the sweep ends.
    """

    def __call__(self, done: int, failed: int, total: int) -> None: ...


class TqdmProgress:
    """A tqdm progress bar of jobs: done / total, rate and ETA, failures as a postfix.

    Parameters
    ----------
    desc : str, optional
        Label of the bar.
    **tqdm_kwargs
        Passed to :class:`tqdm.tqdm` (e.g. ``file``, ``disable``, ``mininterval``).

    Examples
    --------
    >>> bar = TqdmProgress(disable=True)
    >>> bar(0, 0, 10); bar(4, 1, 10); bar.close()
    """

    def __init__(self, desc: str = "jobs", **tqdm_kwargs: Any) -> None:
        self._desc = desc
        self._kwargs = tqdm_kwargs
        self._bar: Any = None
        self._failed = 0

    def __call__(self, done: int, failed: int, total: int) -> None:
        from tqdm.auto import tqdm

        if self._bar is None:
            # jobs done before this run count as the initial position: rate and
            # ETA then describe this run only
            self._bar = tqdm(
                total=total,
                initial=done + failed,
                desc=self._desc,
                unit="job",
                dynamic_ncols=True,
                **self._kwargs,
            )
        self._bar.update(done + failed - self._bar.n)
        if failed != self._failed:
            self._failed = failed
            self._bar.set_postfix(failed=failed, refresh=False)

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()
