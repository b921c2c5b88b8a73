"""The root of a job's noise streams, derived from the job's seed."""

from __future__ import annotations

import numpy as np

__all__ = ["noise_seed"]

#: Words of the job's seed state that make up the entropy of its noise streams.
_WORDS = 4


def noise_seed(job_seed: np.random.SeedSequence, key: int | None = None) -> np.random.SeedSequence:
    """The ``SeedSequence`` a job's noise streams spawn from.

    Its entropy is the first four 32-bit words of the job's seed state
    (``job_seed.generate_state(4)``), followed by ``key`` when one is given (a separate
    stream of the same job, e.g. the recorded noise sample). This is the derivation every
    stored sweep was written with: changing it changes every store's random numbers.

    Parameters
    ----------
    job_seed : numpy.random.SeedSequence
        The job's seed (from the sweep's root seed and the job's position in the space).
    key : int, optional
        A non-negative word naming a stream of the job other than the simulation's.

    Examples
    --------
    >>> root = noise_seed(np.random.SeedSequence(7, spawn_key=(0, 1)))
    >>> len(root.entropy), root.spawn_key
    (4, ())
    >>> len(noise_seed(np.random.SeedSequence(7), key=5).entropy)
    5
    """
    words = [int(x) for x in job_seed.generate_state(_WORDS)]
    return np.random.SeedSequence(words if key is None else [*words, int(key)])
