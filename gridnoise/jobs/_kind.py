"""The job-kind protocol: what the pipeline needs of one kind of sweep job."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import numpy as np
    import xarray as xr

    from gridnoise.config import SweepConfig
    from gridnoise.jobs._context import JobContext
    from gridnoise.jobs._costs import JobCost

__all__ = ["JobKind", "kind_for"]


class JobKind(Protocol):
    """One kind of sweep job (a module such as :mod:`gridnoise.jobs.noise` satisfies it).

    The pipeline (:func:`gridnoise.jobs.prepare_sweep`, ``gridnoise run``) calls these in
    order: :meth:`validate_for_grid`, :meth:`build_space`, :meth:`job_cost`,
    :meth:`job_template`, :meth:`store_depends_on`, :meth:`store_attrs` and :meth:`schemes`
    in the client; :meth:`run` (through ``run_job``, which sweep workers get pickled by
    reference) once per job.
    """

    def build_space(self, cfg: SweepConfig, ctx: JobContext) -> Any:
        """The :class:`sweep.ParameterSpace` of the config."""

    def validate_for_grid(self, cfg: SweepConfig, ctx: JobContext) -> None:
        """Raise :class:`~gridnoise.config.ConfigError` for what only the grid can tell."""

    def job_cost(self, cfg: SweepConfig, ctx: JobContext) -> JobCost:
        """A lower bound of the largest job's time and memory (checked before a store)."""

    def job_template(self, cfg: SweepConfig, ctx: JobContext) -> xr.Dataset:
        """One job's result before it runs: variables (:mod:`gridnoise.contract`), dtypes."""

    def store_depends_on(self, cfg: SweepConfig, template: xr.Dataset) -> dict[str, tuple]:
        """``{variable: sweep axes}`` of the variables that depend on fewer than all axes."""

    def store_attrs(self, cfg: SweepConfig, ctx: JobContext) -> dict:
        """Dataset attributes that describe the kind (``job``, ``title``, ...)."""

    def schemes(self, cfg: SweepConfig, ctx: JobContext) -> set:
        """The integration schemes (:class:`gridnoise.options.Scheme`) the jobs will use."""

    def run(self, params: dict, seed: np.random.SeedSequence, *, config_text: str) -> xr.Dataset:
        """One job: ``params`` of one point of the space, its seed, the job config text."""


def kind_for(cfg: SweepConfig) -> JobKind:
    """The job kind of a config: ``disturbance`` with a ``disturbance:`` section, else ``noise``.

    The one place the kind is chosen; everything after it asks the kind.
    """
    from gridnoise.jobs import disturbance, noise

    return disturbance if cfg.disturbance is not None else noise
