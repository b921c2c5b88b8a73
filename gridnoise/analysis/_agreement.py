"""Simulation against theory, node by node, as z-scores."""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import xarray as xr

from ._common import Source, reads_store, statistic_values

__all__ = ["agreement"]

logger = logging.getLogger(__name__)


@reads_store
def agreement(
    ds: xr.Dataset,
    *,
    variable: str | Sequence[str] = ("variance", "skewness", "kurtosis"),
    threshold: float = 2.0,
) -> xr.Dataset:
    """z-scores of the simulated statistics against the theory, and how many fall within 2σ.

    z = (simulation − theory) / stderr per node and job, with the simulation's standard
    error (``<variable>_stderr``). For consistent data z is close to standard normal, so
    about 95 % of the nodes fall within |z| < 2. The theory is the closed form of the
    reference paper (the Supplement's variance with inertia, label ``eq_moments_SM``, and
    its cumulant formulas); in the long-τ0 limit the standardized cumulants are a_p times
    powers of G1 (main text, label ``eq_moments``).

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract, in memory or dask-backed.
    variable : str or sequence of str
        Statistics among ``"variance"``, ``"skewness"``, ``"kurtosis"`` (those without a
        simulated value, theory or standard error in the dataset are left out).
    threshold : float
        |z| bound counted as agreement (default 2).

    Returns
    -------
    xarray.Dataset
        ``z`` over (statistic, inertia, tau0, n_sources, placement, node), NaN where the
        job is not done or the standard error is not positive; and summaries over
        (statistic, inertia, tau0): ``fraction_within`` (fraction of finite z with
        |z| < threshold), ``n_points`` (finite z), ``z_mean``, ``z_rms``; and
        ``fraction_within_by_n_sources`` over (statistic, inertia, tau0, n_sources).
        Lazy (dask-backed) when the input is: call ``.compute()``.
    """
    names = [variable] if isinstance(variable, str) else list(variable)
    zs, kept = [], []
    for name in names:
        needed = (name, f"theory_{name}", f"{name}_stderr")
        missing = [n for n in needed if n not in ds]
        if missing:
            logger.info("agreement: skipping %s (missing %s)", name, ", ".join(missing))
            continue
        err = ds[f"{name}_stderr"]
        sim = statistic_values(ds, name, Source.SIMULATION)
        zs.append(((sim - ds[f"theory_{name}"]) / err.where(err > 0)).rename("z"))
        kept.append(name)
    if not zs:
        raise KeyError(f"none of {names} has simulation, theory and stderr variables")
    z = xr.concat(zs, "statistic").assign_coords(statistic=kept)
    z.attrs = {"units": "1", "long_name": "(simulation - theory) / stderr"}
    finite = z.notnull()
    within = (abs(z) < threshold) & finite
    pooled = [d for d in ("n_sources", "placement", "node") if d in z.dims]
    count = finite.sum(pooled)
    per_m = [d for d in pooled if d != "n_sources"]
    count_m = finite.sum(per_m)
    out = xr.Dataset(
        {
            "z": z,
            "fraction_within": within.sum(pooled) / count.where(count > 0),
            "n_points": count,
            "z_mean": z.mean(pooled, skipna=True),
            "z_rms": np.sqrt((z**2).mean(pooled, skipna=True)),
            "fraction_within_by_n_sources": within.sum(per_m) / count_m.where(count_m > 0),
        }
    )
    out["fraction_within"].attrs = {
        "units": "1",
        "long_name": f"fraction of nodes with |z| < {threshold:g}",
    }
    out.attrs["threshold"] = threshold
    return out
