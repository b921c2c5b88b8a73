"""Frequency and line-flow analyses: the most non-Gaussian elements, flow distance decay.

Both read the frequency and flow observables (``observables: [angle, frequency, flow]``): over
``node`` the ``frequency_*`` variables, over ``line`` the ``flow_*`` variables with the
coordinates ``from_bus`` and ``to_bus``.
"""

from __future__ import annotations

import enum

import numpy as np
import xarray as xr

from ._common import choice, job_ok

__all__ = ["Ranking", "flow_distance_decay", "most_non_gaussian"]

_JOB_AXES = ("inertia", "tau0", "n_sources", "placement")


class Ranking(enum.StrEnum):
    """What :func:`most_non_gaussian` ranks by."""

    skewness = "skewness"  # |skewness|
    kurtosis = "kurtosis"  # excess kurtosis
    exceedance = "exceedance"  # frequency_exceedance or loading_exceedance


def _variable(ds: xr.Dataset, observable: str, by: Ranking, theory: bool) -> xr.DataArray:
    if by is Ranking.exceedance:
        name = "frequency_exceedance" if observable == "frequency" else "loading_exceedance"
        if theory:
            name = "theory_frequency_exceedance" if observable == "frequency" else None
    else:
        name = f"{'theory_' if theory else ''}{observable}_{by.value}"
    if name is None or name not in ds:
        raise ValueError(
            f"the dataset has no {name or 'theory loading exceedance'}: "
            "was it written with observables: [angle, frequency, flow]?"
        )
    value = ds[name]
    ok = job_ok(ds)
    if ok is not None and not theory:
        value = value.where(ok)
    return np.abs(value) if by is Ranking.skewness else value


def most_non_gaussian(
    ds: xr.Dataset,
    observable: str = "flow",
    by: str = "skewness",
    top: int = 10,
    *,
    theory: bool = False,
) -> xr.Dataset:
    """The ``top`` nodes or lines with the largest |skewness|, kurtosis or exceedance.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep store with frequency or flow observables.
    observable : {"flow", "frequency"}
        Lines (``flow_*``, ``loading_exceedance``) or nodes (``frequency_*``).
    by : {"skewness", "kurtosis", "exceedance"}
        |skewness|, excess kurtosis, or the exceedance fraction.
    top : int
        How many to return.
    theory : bool
        Rank by the exact theory (``theory_*``) instead of the simulation.

    Returns
    -------
    xarray.Dataset
        Over ``rank`` (0 = most non-Gaussian): ``score`` (the statistic averaged over every
        finished job), ``worst`` (its largest value over the jobs), and the element:
        ``line`` (position), ``from_bus``, ``to_bus`` for flows, ``node`` (bus number) for
        frequencies.
    """
    if observable not in ("flow", "frequency"):
        raise ValueError(f"observable must be 'flow' or 'frequency', got {observable!r}")
    by = choice(Ranking, by, "by")
    value = _variable(ds, observable, by, theory)
    axes = [a for a in _JOB_AXES if a in value.dims]
    score = value.mean(axes).compute()
    worst = value.max(axes).compute()
    element = "line" if observable == "flow" else "node"
    s = np.nan_to_num(score.values, nan=-np.inf)
    order = np.argsort(-s, kind="stable")[: int(top)]
    order = order[np.isfinite(s[order])]
    out = xr.Dataset(
        {
            "score": ("rank", score.values[order], {"long_name": f"{by.value} averaged over jobs"}),
            "worst": ("rank", worst.values[order], {"long_name": f"largest {by.value} over jobs"}),
        }
    )
    if element == "line":
        out["line"] = ("rank", order.astype(np.int64))
        for c in ("from_bus", "to_bus"):
            if c in ds.coords or c in ds:
                out[c] = ("rank", np.asarray(ds[c].values)[order])
    else:
        out["node"] = ("rank", np.asarray(ds["node"].values)[order])
    out.attrs.update(
        observable=observable, ranked_by=by.value, source="theory" if theory else "simulated"
    )
    return out


def flow_distance_decay(ds: xr.Dataset, statistics=("skewness", "kurtosis")) -> xr.Dataset:
    """Flow statistics against the line's hop distance to the nearest source.

    A line's distance is that of its nearer end (the ``distance`` coordinate of its
    ``from_bus`` and ``to_bus`` nodes). |skewness| is used for the skewness.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep store with flow observables.
    statistics : sequence of {"variance", "skewness", "kurtosis"}

    Returns
    -------
    xarray.Dataset
        Per job axis (inertia, tau0, n_sources) and ``distance`` (hops): ``<stat>`` the
        mean over the lines and placements at that distance, ``<stat>_stderr`` its
        standard error over them, ``count`` the lines behind it.
    """
    if "flow_variance" not in ds or "distance" not in ds:
        raise ValueError(
            "the dataset has no flow_* or distance: was it written with "
            "observables: [angle, frequency, flow]?"
        )
    position = {int(b): k for k, b in enumerate(np.asarray(ds["node"].values))}
    ends = np.array(
        [
            [position[int(a)], position[int(b)]]
            for a, b in zip(ds["from_bus"].values, ds["to_bus"].values, strict=True)
        ]
    )
    hops = ds["distance"].where(ds["distance"] >= 0).compute()
    line_hops = np.fmin(
        hops.isel(node=xr.DataArray(ends[:, 0], dims="line")),
        hops.isel(node=xr.DataArray(ends[:, 1], dims="line")),
    )
    ok = job_ok(ds)
    out = {}
    finite = line_hops.values[np.isfinite(line_hops.values)]
    levels = np.arange(int(finite.max()) + 1) if finite.size else np.arange(0)
    for stat in statistics:
        value = ds[f"flow_{stat}"]
        if ok is not None:
            value = value.where(ok)
        value = (np.abs(value) if stat == "skewness" else value).compute()
        value, lh = xr.broadcast(value, line_hops)
        means, errs, counts = [], [], []
        for h in levels:
            sel = value.where(lh == h)
            n = sel.notnull().sum(["line", "placement"])
            mean = sel.mean(["line", "placement"])
            std = sel.std(["line", "placement"], ddof=1)
            means.append(mean)
            errs.append(std / np.sqrt(n.where(n > 1)))
            counts.append(n)
        out[stat] = xr.concat(means, dim="distance")
        out[f"{stat}_stderr"] = xr.concat(errs, dim="distance")
        out["count"] = xr.concat(counts, dim="distance")
    res = xr.Dataset(out).assign_coords(distance=("distance", levels))
    res.attrs["distance"] = "hops from the line's nearer end to the nearest source"
    return res
