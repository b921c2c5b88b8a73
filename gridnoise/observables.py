"""Frequency and line-flow variables of a noise job's result (issue #12).

With ``observables: [angle, frequency, flow]`` a job stores, besides the angle
statistics, the statistics of the frequency deviation δf_i = θ̇_i/2π (Hz, absolute) over
``node`` and of the line-flow deviation δF (pu on the case's base, oriented from → to as
in the case) over ``line``, simulated (:func:`gridnoise.dynamics.simulate` with
``observables``) and exact (:func:`gridnoise.theory.frequency_cumulants`,
:func:`~gridnoise.theory.flow_cumulants`, :func:`~gridnoise.theory.edgeworth_exceedance`,
:func:`~gridnoise.theory.rice_upcrossings`). The names are a contract (README, "Dataset
contract"). This module holds the template (:func:`template_variables`), the simulation
arguments (:func:`simulate_arguments`) and the filling of a job's result (:func:`fill`);
``gridnoise.job`` calls each once.
"""

from __future__ import annotations

import logging

import numpy as np

logger = logging.getLogger(__name__)

__all__ = [
    "LINE_COORDS",
    "angle_theory",
    "fill",
    "requested",
    "simulate_arguments",
    "store_attrs",
    "template_variables",
]

#: Variables over ``line`` that xarray reads as coordinates (store attribute ``coordinates``).
LINE_COORDS = ("from_bus", "to_bus", "rating")

_STATS = {
    "mean": ("", "mean {what}"),
    "variance": ("2", "variance kappa2 of the {what}"),
    "skewness": (None, "standardized skewness kappa3/kappa2^1.5 of the {what}"),
    "kurtosis": (None, "standardized excess kurtosis kappa4/kappa2^2 of the {what}"),
}
_WHAT = {"frequency": ("Hz", "frequency deviation theta'/2pi (absolute)"),
         "flow": ("pu", "line-flow deviation (from -> to, pu on the case's base)")}


def requested(cfg) -> tuple[str, ...]:
    """The observables besides ``angle`` that a config asks for (``frequency``, ``flow``)."""
    return tuple(str(o) for o in cfg.observables if str(o) != "angle")


def _moment_spec(name: str, simulate: bool) -> dict:
    unit, what = _WHAT[name]
    out = {}
    for stat, (power, text) in _STATS.items():
        units = "1" if power is None else unit + power
        if simulate:
            out[f"{name}_{stat}"] = (units, text.format(what=what))
            out[f"{name}_{stat}_stderr"] = (units, f"standard error of {name}_{stat} (batch means)")
        if stat != "mean":
            out[f"theory_{name}_{stat}"] = (units, "exact stationary " + text.format(what=what)
                                            + " (linearised dynamics)")
    return out


def _event_spec(cfg, name: str, simulate: bool) -> dict:
    thr = cfg.thresholds
    out = {}
    if name == "frequency":
        if simulate:
            out["frequency_exceedance"] = ("1", f"fraction of sampled time with |df| > "
                                           f"{thr.frequency:g} Hz")
            out["frequency_upcrossings"] = ("1/h", f"upcrossings of +{thr.frequency:g} Hz per "
                                            "hour (sampled at every sample step)")
        out["theory_frequency_exceedance"] = (
            "1", f"P(|df| > {thr.frequency:g} Hz): Gaussian tail of the exact variance with the "
            "Edgeworth correction from the exact skewness and kurtosis")
        out["theory_frequency_upcrossings"] = (
            "1/h", f"Rice's formula for upcrossings of +{thr.frequency:g} Hz per hour from the "
            "exact variances of df and d(df)/dt (Gaussian); NaN where Var d(df)/dt is infinite")
    elif simulate:
        out["loading_exceedance"] = ("1", f"fraction of sampled time with |F0 + dF| / rating > "
                                     f"{thr.loading:g}; NaN without a rating")
    if simulate:
        for key in list(out):
            if not key.startswith("theory_"):
                units = out[key][0]
                out[f"{key}_stderr"] = (units, f"standard error of {key} (batch means)")
    return out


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
    sizes = {"frequency": ("node", grid.n_buses), "flow": ("line", grid.n_branches)}
    data = {}
    for name in names:
        dim, size = sizes[name]
        spec = _moment_spec(name, cfg.simulate) | _event_spec(cfg, name, cfg.simulate)
        for key, (units, long_name) in spec.items():
            data[key] = (dim, np.full(size, np.nan), {"units": units, "long_name": long_name})
    if "flow" in names:
        lines = grid.lines
        data["from_bus"] = ("line", grid.bus_numbers[lines[:, 0]].astype(np.int64),
                            {"units": "1", "long_name": "case bus number of the line's from end"})
        data["to_bus"] = ("line", grid.bus_numbers[lines[:, 1]].astype(np.int64),
                          {"units": "1", "long_name": "case bus number of the line's to end"})
        data["rating"] = ("line", np.array(grid.rating_mva, dtype=np.float64),
                          {"units": "MVA", "long_name": "thermal rating RATE_A (summed over "
                           "merged parallel branches; NaN where none or Kron-made)"})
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
        out["conventions"] = ("angles relative to the centre of inertia (weights m; d where "
                              "sum m = 0); kurtosis is the excess one")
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
