"""Errors raised by the ensemble integrator."""

from __future__ import annotations

__all__ = ["SimulationError"]


class SimulationError(RuntimeError):
    """An ensemble run diverged: NaN, blow-up or loss of synchrony.

    Loss of synchrony means that some line's angle difference ``|θ_i − θ_j|`` passed
    π/2 (the edge of the stable branch of `eq:powerflow`); blow-up and NaN are caught
    by the same test, since a diverging angle passes π/2 on some line first.

    Parameters
    ----------
    message : str
        What happened, with the job's parameters and a safe step.
    reason : str
        ``"synchrony"`` (a line angle passed π/2 or became NaN).
    time : float
        Simulated time (s) at which the divergence was detected.
    dt : float
        Step (s) that was used.
    safe_dt : float
        A step (s) that the integrator suggests for a rerun: smaller than ``dt`` only
        where ``dt`` is within a factor of two of the scheme's stability limit (else
        ``dt`` itself: the noise, not the step, drove the grid out of synchrony).
    parameters : dict
        The job's parameters (scheme, dynamics, dt, seed, sources, ...).

    Notes
    -----
    A sweep catches this exception, records the job as failed with ``str(error)`` and
    goes on with the next job.
    """

    def __init__(
        self, message: str, *, reason: str, time: float, dt: float, safe_dt: float, parameters: dict
    ) -> None:
        super().__init__(message)
        self.reason = reason
        self.time = time
        self.dt = dt
        self.safe_dt = safe_dt
        self.parameters = dict(parameters)

    def __reduce__(self):  # keyword-only arguments: pickle (dask) needs the recipe
        return (
            _rebuild,
            (str(self), self.reason, self.time, self.dt, self.safe_dt, self.parameters),
        )

    def with_sources(self, labels) -> SimulationError:
        """The same failure with the sources named by ``labels`` (e.g. the case's bus
        numbers, one per source) instead of node indices, in the message too."""
        params = dict(self.parameters, sources=[int(v) for v in labels])
        message = str(self).replace(str(self.parameters), str(params))
        return SimulationError(
            message,
            reason=self.reason,
            time=self.time,
            dt=self.dt,
            safe_dt=self.safe_dt,
            parameters=params,
        )


def _rebuild(message, reason, time, dt, safe_dt, parameters) -> SimulationError:
    return SimulationError(
        message, reason=reason, time=time, dt=dt, safe_dt=safe_dt, parameters=parameters
    )
