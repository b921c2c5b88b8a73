"""Frequency and line-flow variables of a noise job's result (``observables:``).

With ``observables: [angle, frequency, flow]`` a job stores, besides the angle
statistics, the statistics of the frequency deviation δf_i = θ̇_i/2π (Hz, absolute) over
``node`` and of the line-flow deviation δF (pu on the case's base, oriented from → to as
in the case) over ``line``, simulated (:func:`gridnoise.dynamics.simulate` with
``observables``) and exact (:func:`gridnoise.theory.frequency_cumulants`,
:func:`~gridnoise.theory.flow_cumulants`, :func:`~gridnoise.theory.edgeworth_exceedance`,
:func:`~gridnoise.theory.rice_upcrossings`). The names are a contract (``docs/dataset.md``).
This module holds the template (:func:`template_variables`), the simulation arguments
(:func:`simulate_arguments`) and the filling of a job's result (:func:`fill`);
the noise kind (:mod:`gridnoise.jobs.noise`) calls each once. The variables' names, dims,
units and long names are the contract's (:data:`gridnoise.contract.VARIABLES`).
"""

from __future__ import annotations

import logging

import numpy as np

from gridnoise.contract import (
    LINE,
    LINE_COORDS,
    NODE,
    OBSERVABLE_SIMULATED,
    OBSERVABLE_THEORY,
    VARIABLES,
)

logger = logging.getLogger(__name__)

__all__ = [
    "angle_theory",
    "fill",
    "requested",
    "simulate_arguments",
    "store_attrs",
    "template_variables",
]


def requested(cfg) -> tuple[str, ...]:
    """The observables besides ``angle`` that a config asks for (``frequency``, ``flow``)."""
    return tuple(str(o) for o in cfg.observables if str(o) != "angle")


def _names(cfg, name: str) -> tuple[str, ...]:
    """The store variables of one observable: the simulated ones if the config simulates."""
    return (OBSERVABLE_SIMULATED[name] if cfg.simulate else ()) + OBSERVABLE_THEORY[name]


def template_variables(cfg, ctx) -> dict:
    """The template variables ``{name: (dims, values, attrs)}`` of the requested observables.

    Over ``node``: ``frequency_*`` (and ``theory_frequency_*``); over ``line`` (the
    prepared branches, in the grid's order): ``flow_*``, ``loading_exceedance`` and the
    coordinates ``from_bus``, ``to_bus`` (case bus numbers) and ``rating`` (MVA, NaN
    where the case has none). Empty for ``observables: [angle]``.
    """
    names = requested(cfg)
    if not names:
        return {}
    grid = ctx.grid
    sizes = {NODE: grid.n_buses, LINE: grid.n_branches}
    fields = {
        "frequency_threshold": cfg.thresholds.frequency,
        "loading_threshold": cfg.thresholds.loading,
    }
    data = {}
    for name in names:
        for key in _names(cfg, name):
            v = VARIABLES[key]
            data[key] = (v.dims, np.full(sizes[v.dims[0]], np.nan), v.attrs(**fields))
    if "flow" in names:
        lines = grid.lines
        values = {
            "from_bus": grid.bus_numbers[lines[:, 0]].astype(np.int64),
            "to_bus": grid.bus_numbers[lines[:, 1]].astype(np.int64),
            "rating": np.array(grid.rating_mva, dtype=np.float64),
        }
        for key in LINE_COORDS:
            data[key] = (VARIABLES[key].dims, values[key], VARIABLES[key].attrs())
    return data


def store_attrs(cfg, attrs: dict) -> dict:
    """Store attributes the observable keys add to ``attrs`` (none at their defaults)."""
    out: dict = {}
    names = requested(cfg)
    if "flow" in names:
        out["coordinates"] = " ".join([attrs.get("coordinates", ""), *LINE_COORDS]).strip()
    if names:
        out["frequency_threshold"] = float(cfg.thresholds.frequency)  # Hz
        out["loading_threshold"] = float(cfg.thresholds.loading)  # fraction of the rating
        out["frequency_convention"] = "absolute frequency deviation theta'/2pi in Hz"
    if cfg.angle_reference != "mean":
        out["comment"] = (
            "angles relative to the centre of inertia (weights m; d where "
            "sum m = 0); kurtosis is the excess one"
        )
    return out


def angle_theory(cfg) -> dict:
    """Keyword arguments of :func:`~gridnoise.theory.stationary_cumulants` (angle reference)."""
    if cfg.angle_reference == "mean":
        return {}
    return {"angle_reference": str(cfg.angle_reference)}


def simulate_arguments(cfg, ctx, label: str) -> dict:
    """Keyword arguments of :func:`gridnoise.dynamics.simulate` for the observables."""
    names = requested(cfg)
    out: dict = {}
    if cfg.angle_reference != "mean":
        from gridnoise.theory import reference_weights

        m, d = ctx.profile(label)
        out["angle_weights"] = reference_weights(m, d, str(cfg.angle_reference))
    if not names:
        return out
    grid = ctx.grid
    out["observables"] = names
    out["frequency_threshold"] = float(cfg.thresholds.frequency)
    out["loading_limit"] = cfg.thresholds.loading * np.asarray(grid.rating_mva) / grid.base_mva
    return out


def _store(out, res, grid) -> None:
    """The simulated observables (``SimulationResult.observables``) into the job's result."""
    sign = np.where(np.asarray(grid.reversed_edges), -1.0, 1.0)  # system edges -> case lines
    for key, value in res.observables.items():
        if key not in out:
            continue
        odd = key in ("flow_mean", "flow_skewness")
        out[key][:] = value * sign if odd else value


def _theory(out, cfg, ctx, label, sources, noise, dt) -> None:
    from gridnoise.theory import (
        edgeworth_exceedance,
        flow_cumulants,
        frequency_cumulants,
        frequency_derivative_variance,
        rice_upcrossings,
        standardize,
    )

    m, d = ctx.profile(label)
    lap = ctx.op.laplacian
    if hasattr(noise, "rates"):
        kw = {"rates": noise.rates}
    else:
        kw = {"source_cumulants": noise.stationary_cumulants(dt)}
    rho = getattr(noise, "correlation", 0.0)
    if rho > 0.0:  # correlated sources (gridnoise.noise.CommonFactorNoise)
        kw["correlation"] = rho
    names = requested(cfg)
    if "frequency" in names:
        var, skew, kurt = standardize(frequency_cumulants(lap, m, d, sources, noise.tau0, **kw))
        out["theory_frequency_variance"][:] = var
        out["theory_frequency_skewness"][:] = skew
        out["theory_frequency_kurtosis"][:] = kurt
        thr = cfg.thresholds.frequency
        out["theory_frequency_exceedance"][:] = edgeworth_exceedance(var, skew, kurt, thr)
        dvar = frequency_derivative_variance(lap, m, d, sources, noise.tau0, **kw)
        out["theory_frequency_upcrossings"][:] = rice_upcrossings(var, dvar, thr)
    if "flow" in names:
        kappa = flow_cumulants(lap, m, d, sources, noise.tau0, ctx.grid.lines, **kw)
        var, skew, kurt = standardize(kappa)
        out["theory_flow_variance"][:] = var
        out["theory_flow_skewness"][:] = skew
        out["theory_flow_kurtosis"][:] = kurt


def fill(out, cfg, ctx, *, label: str, sources, noise, dt: float, res) -> None:
    """Fill the observables' variables of one job: simulated (``res``, if any) and theory.

    Parameters
    ----------
    out : xarray.Dataset
        The job's result from the template (modified in place).
    cfg, ctx
        The sweep config and job context.
    label : str
        Inertia profile label.
    sources : ndarray of int
        Source node indices.
    noise : NoiseProcess
        The job's noise process.
    dt : float
        Step (s) of the simulation (the theory of held noise uses it).
    res : SimulationResult or None
        None for theory-only or failed jobs.
    """
    if not requested(cfg):
        return
    if res is not None:
        _store(out, res, ctx.grid)
    _theory(out, cfg, ctx, label, np.asarray(sources), noise, dt)
