"""Helpers shared by the analyses: reading the dataset contract, masks, binning, regression.

Every helper works on dask-backed datasets without loading them: masks and one-hot bin
indicators are built lazily and reduced with :func:`xarray.dot` (an einsum, so no
broadcast product is ever materialised), and only the reduced, small results are computed.
"""

from __future__ import annotations

import enum
import functools
import logging
from collections.abc import Sequence

import numpy as np
import xarray as xr
import yaml
from scipy import stats

from gridnoise.contract import JOB_DIMS, LAYOUT_DIMS, PLACEMENT_COORDS

__all__ = [
    "JOB_DIMS",
    "LAYOUT_DIMS",
    "NodeClass",
    "Source",
    "STATISTIC_ORDER",
    "as_variables",
    "binned_moments",
    "choice",
    "config_of",
    "injected_cumulants",
    "job_ok",
    "mean_and_stderr",
    "node_class_mask",
    "ols",
    "reads_store",
    "statistic_values",
]

logger = logging.getLogger(__name__)

#: Coordinates a store has beside its dimension coordinates: the placement-only layout,
#: the inertia entries' profile names and the failed jobs' messages.
_LAYOUT_COORDS = PLACEMENT_COORDS
_LABEL_COORDS = ("inertia_profile", "error")
#: Cumulant order p of each standardized statistic (variance is p = 2).
STATISTIC_ORDER = {"variance": 2, "skewness": 3, "kurtosis": 4}


class Source(enum.StrEnum):
    """Where the statistics come from: the simulated ensemble or the closed-form theory."""

    SIMULATION = "simulation"
    THEORY = "theory"


class NodeClass(enum.StrEnum):
    """Which nodes enter an average: every node, the noisy ones, or the others."""

    ALL = "all"
    SOURCE = "source"
    NONSOURCE = "nonsource"


def as_variables(ds: xr.Dataset) -> xr.Dataset:
    """The dataset as the analyses read it: layout coordinates (``is_source``, ``distance``,
    ``resistance_distance``) as data variables, label coordinates (``inertia_profile``,
    ``error``) dropped, so that the statistics carry their dimension coordinates only (and merge).
    Stores written before the layout coordinates existed pass through unchanged."""
    layout = [c for c in _LAYOUT_COORDS if c in ds.coords]
    labels = [c for c in _LABEL_COORDS if c in ds.coords]
    return ds.reset_coords(layout).drop_vars(labels)


def reads_store(analysis):
    """Decorator of an analysis ``f(ds, ...)``: it reads :func:`as_variables` of ``ds``, and
    its result keeps the store's ``inertia_profile`` coordinate beside ``inertia``."""

    @functools.wraps(analysis)
    def wrapper(ds: xr.Dataset, *args, **kwargs):
        out = analysis(as_variables(ds), *args, **kwargs)
        if "inertia_profile" in ds.coords and "inertia" in out.dims:
            profile = ds.inertia_profile.sel(inertia=out.inertia)
            out = out.assign_coords(inertia_profile=profile.compute())
        return out

    return wrapper


def choice(enum_cls: type[enum.Enum], value, name: str):
    """Convert a user string into a member of `enum_cls`, naming the allowed values on error.

    Raises
    ------
    ValueError
        If `value` is not one of the enum's values.
    """
    try:
        return enum_cls(value)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in enum_cls)
        raise ValueError(f"{name}={value!r} is not one of {allowed}") from None


def config_of(ds: xr.Dataset) -> dict:
    """The sweep configuration parsed from the dataset's ``config`` attribute (YAML text).

    Returns an empty dict when the attribute is missing or is not a YAML mapping.
    """
    text = ds.attrs.get("config")
    if isinstance(text, dict):
        return text
    if not isinstance(text, str):
        return {}
    try:
        cfg = yaml.safe_load(text)
    except yaml.YAMLError as err:
        logger.warning("config attribute is not valid YAML (%s); ignoring it", err)
        return {}
    return cfg if isinstance(cfg, dict) else {}


def _from_config(ds: xr.Dataset, key: str) -> xr.DataArray | None:
    noise = config_of(ds).get("noise")
    if not isinstance(noise, dict):
        return None
    if key not in noise and str(noise.get("model", "")).lower() in ("gaussian", "normal", "ou"):
        return xr.DataArray(0.0)
    value = noise.get(key)
    if isinstance(value, int | float) and not isinstance(value, bool):
        return xr.DataArray(float(value))
    if isinstance(value, list) and "tau0" in ds.coords and len(value) == ds.sizes["tau0"]:
        return xr.DataArray(np.asarray(value, float), dims="tau0", coords={"tau0": ds.tau0})
    return None


def _measured(ds: xr.Dataset, name: str) -> xr.DataArray | None:
    if name not in ds:
        return None
    da = ds[name]
    if "node" in da.dims and "is_source" in ds:
        da = da.where(ds.is_source)
    keep = [d for d in ("inertia", "tau0") if d in da.dims]
    value = da.mean([d for d in da.dims if d not in keep], skipna=True).compute()
    return value if bool(np.isfinite(value).any()) else None


def injected_cumulants(ds: xr.Dataset) -> tuple[xr.DataArray, xr.DataArray]:
    """The injected noise's standardized skewness a3 and excess kurtosis a4.

    Looked up, in this order, in the attributes ``noise_skewness_target`` and
    ``noise_kurtosis_target``, in the ``noise`` section of the YAML ``config`` attribute
    (``skewness``, ``kurtosis``; zero for a Gaussian model), and finally as the mean of
    the measured ``noise_skewness`` and ``noise_kurtosis`` variables over every job
    dimension except ``inertia`` and ``tau0``.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract.

    Returns
    -------
    a3, a4 : xarray.DataArray
        Dimensionless; scalars, or over ``tau0`` (and ``inertia``) when they come from the
        measured noise. NaN where unknown. The attribute ``origin`` says which source was
        used (``attrs``, ``config``, ``measured`` or ``unknown``).
    """
    result = []
    for stat in ("skewness", "kurtosis"):
        lookups = (
            ("attrs", lambda s=stat: ds.attrs.get(f"noise_{s}_target")),
            ("config", lambda s=stat: _from_config(ds, s)),
            ("measured", lambda s=stat: _measured(ds, f"noise_{s}")),
        )
        found = "unknown", xr.DataArray(np.nan)
        for origin, lookup in lookups:
            value = lookup()
            if value is not None:
                found = (
                    origin,
                    value if isinstance(value, xr.DataArray) else xr.DataArray(float(value)),
                )
                break
        value = found[1].copy()
        value.attrs = {"origin": found[0], "units": "1"}
        value.name = "a3" if stat == "skewness" else "a4"
        result.append(value)
    return result[0], result[1]


def job_ok(ds: xr.Dataset) -> xr.DataArray | None:
    """Boolean mask over the job dimensions of jobs that finished and did not fail.

    ``None`` when the dataset has neither a ``done`` nor a ``failed`` variable.
    """
    ok = None
    if "done" in ds:
        ok = ds.done.astype(bool)
    if "failed" in ds:
        not_failed = ~ds.failed.astype(bool)
        ok = not_failed if ok is None else ok & not_failed
    return ok


def statistic_values(ds: xr.Dataset, statistic: str, source: Source) -> xr.DataArray:
    """The per-node values of one statistic from the simulation or the theory.

    Simulated values are masked (NaN) where their job is not done or failed.

    Raises
    ------
    KeyError
        If the dataset lacks the variable.
    """
    name = statistic if source is Source.SIMULATION else f"theory_{statistic}"
    if name not in ds:
        raise KeyError(f"the dataset has no variable {name!r} (needed for {source.value})")
    da = ds[name]
    ok = job_ok(ds) if source is Source.SIMULATION else None
    return da if ok is None else da.where(ok)


def node_class_mask(ds: xr.Dataset, node_class: str | xr.DataArray) -> xr.DataArray | None:
    """Boolean mask over (n_sources, placement, node) of the nodes in a class.

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset of the sweep contract (needs ``is_source`` for the source classes).
    node_class : {"all", "source", "nonsource"} or xarray.DataArray
        A class name, or a boolean mask broadcastable against the node variables.

    Returns
    -------
    xarray.DataArray or None
        ``None`` for ``"all"``.
    """
    if isinstance(node_class, xr.DataArray):
        return node_class.astype(bool)
    cls = choice(NodeClass, node_class, "node_class")
    if cls is NodeClass.ALL:
        return None
    if "is_source" not in ds:
        raise KeyError(f"node_class={cls.value!r} needs the variable 'is_source'")
    is_source = ds.is_source.astype(bool)
    return is_source if cls is NodeClass.SOURCE else ~is_source


def binned_moments(
    x: xr.DataArray,
    onehot: xr.DataArray,
    dims: Sequence[str],
    extra: dict[str, xr.DataArray] | None = None,
) -> xr.Dataset:
    """Lazy per-bin count, sum and sum of squares of `x` over `dims`.

    Parameters
    ----------
    x : xarray.DataArray
        Values, NaN where missing.
    onehot : xarray.DataArray
        Boolean bin membership with one extra (bin) dimension, broadcastable to `x`.
    dims : sequence of str
        Dimensions summed over.
    extra : dict, optional
        Further arrays whose sums over the valid points of `x` are wanted, by name.

    Returns
    -------
    xarray.Dataset
        ``n_points``, ``sum``, ``sum2`` and ``sum_<name>`` for each `extra` array; still
        dask-backed when `x` is.
    """
    w = onehot.astype(float)
    valid = x.notnull()
    out = {
        "n_points": xr.dot(valid.astype(float), w, dim=list(dims)),
        "sum": xr.dot(x.fillna(0.0), w, dim=list(dims)),
        "sum2": xr.dot((x * x).fillna(0.0), w, dim=list(dims)),
    }
    for name, arr in (extra or {}).items():
        out[f"sum_{name}"] = xr.dot(arr.where(valid).fillna(0.0), w, dim=list(dims))
    return xr.Dataset(out)


def mean_and_stderr(moments: xr.Dataset) -> tuple[xr.DataArray, xr.DataArray]:
    """Mean and standard error of the mean (sample std / sqrt(n)) from :func:`binned_moments`.

    The standard error is NaN where a bin holds fewer than two values.
    """
    n = moments["n_points"]
    some, several = n.where(n > 0), n.where(n > 1)  # NaN, not 0/0, in empty bins
    mean = moments["sum"] / some
    var = (moments["sum2"] - n * mean**2) / (several - 1)
    return mean, np.sqrt(var.clip(min=0.0) / several)


def ols(x, y, confidence: float = 0.95) -> dict[str, float]:
    """Ordinary least-squares line y = intercept + slope x over the finite points.

    Parameters
    ----------
    x, y : array_like
        Abscissae and ordinates (non-finite pairs are dropped).
    confidence : float
        Two-sided confidence level of the slope's interval (Student t with n − 2 degrees
        of freedom on the regression standard error).

    Returns
    -------
    dict
        ``slope``, ``slope_stderr``, ``slope_ci_low``, ``slope_ci_high``, ``intercept``
        and ``n`` (points used). NaN where fewer than two distinct x values remain; the
        standard error and interval are NaN with exactly two points.
    """
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    n = x.size
    nan = dict.fromkeys(
        ("slope", "slope_stderr", "slope_ci_low", "slope_ci_high", "intercept"), np.nan
    )
    if n < 2 or np.ptp(x) == 0:
        return {**nan, "n": n}
    xm, ym = x.mean(), y.mean()
    sxx = np.sum((x - xm) ** 2)
    slope = np.sum((x - xm) * (y - ym)) / sxx
    intercept = ym - slope * xm
    if n > 2:
        resid = y - intercept - slope * x
        se = np.sqrt(np.sum(resid**2) / (n - 2) / sxx)
        half = stats.t.ppf(0.5 + confidence / 2, n - 2) * se
    else:
        se = half = np.nan
    return {
        "slope": slope,
        "slope_stderr": se,
        "slope_ci_low": slope - half,
        "slope_ci_high": slope + half,
        "intercept": intercept,
        "n": n,
    }
