"""What one client can plan: the jobs and random draws of a space, bounded before a store.

Planning a sweep holds, in the client, the store's masks and a job index per job to run
(numpy arrays: bytes per job) and every random draw of the space, made and hashed once
for the store's identity (:meth:`ParameterSpace.fingerprint`: Python objects, tens of
microseconds each). Jobs are then built and submitted one batch at a time. A space past
:data:`MAX_JOBS` jobs or :data:`MAX_DRAWS` draws is refused before anything is written
(:func:`check_plannable`), so that its planning never runs for minutes or fills the
client's memory; such a sweep is split into several stores.

The limits come from ``python benchmarks/planning_scale.py`` (a gridnoise sweep on
case118, from its config to its first job submitted) on a 2-core AMD EPYC under load
10-19, where wall times ran several times the client's CPU time.
"""

from __future__ import annotations

from ._space import ParameterSpace

__all__ = ["MAX_DRAWS", "MAX_JOBS", "SpaceTooLargeError", "check_plannable"]

#: The most jobs one space (one store) may hold. Measured from the config to the first
#: job submitted (12,000 random draws each): 12,000 jobs 5.6 s of the client's CPU time
#: and 430 MB of peak RSS, 1,200,000 jobs 6.2 s and 446 MB, 3,600,000 jobs 7.3 s and
#: 476 MB (wall times 30, 41 and 70 s under load 19): about 0.5 µs and 14 bytes a job.
#: The limit leaves a margin of 1.8 below the largest space measured.
MAX_JOBS = 2_000_000
#: The most random draws one space may make (all of them are made in the client, and
#: kept, to fingerprint the store). Measured: 118,000 draws (placements of 1 to 118
#: buses) took the planning from 5.6 s to 15.8 s of the client's CPU time (the
#: fingerprint alone 51 µs a draw) and its peak RSS from 430 to 623 MB; 100,000 draws
#: thus cost about 10 s and 160 MB.
MAX_DRAWS = 100_000


class SpaceTooLargeError(ValueError):
    """A space with more jobs or random draws than one client plans (one line).

    Attributes
    ----------
    what : {"jobs", "draws"}
        Which limit.
    count, limit : int
        The space's count, and the limit.
    """

    def __init__(self, what: str, count: int, limit: int) -> None:
        self.what, self.count, self.limit = what, count, limit
        name = "MAX_JOBS" if what == "jobs" else "MAX_DRAWS"
        noun = "jobs" if what == "jobs" else "random draws"
        super().__init__(
            f"the space has {count:,} {noun}, more than the {limit:,} one store plans "
            f"(sweep.{name}); split the sweep into several stores"
        )


def check_plannable(space: ParameterSpace) -> None:
    """Refuse a space that one client cannot plan in seconds (O(1): sizes only).

    Raises
    ------
    SpaceTooLargeError
        If ``space`` has more than :data:`MAX_JOBS` jobs or :data:`MAX_DRAWS` random draws.

    Examples
    --------
    >>> from sweep import Axis, ParameterSpace
    >>> check_plannable(ParameterSpace([Axis("a", [1, 2])], seed=0))
    """
    if space.size > MAX_JOBS:
        raise SpaceTooLargeError("jobs", space.size, MAX_JOBS)
    if space.draw_count > MAX_DRAWS:
        raise SpaceTooLargeError("draws", space.draw_count, MAX_DRAWS)
