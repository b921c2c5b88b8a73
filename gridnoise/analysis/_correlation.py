"""Correlation time of a power feed-in series (the Supplement's normalized correlator)."""

from __future__ import annotations

import enum
import logging

import numpy as np
import xarray as xr

from ._common import choice

__all__ = ["CorrelationMethod", "correlation_time", "correlator"]

logger = logging.getLogger(__name__)


class CorrelationMethod(enum.StrEnum):
    """How τ0 is read off the correlator."""

    FIT = "fit"
    INTEGRAL = "integral"


def correlator(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Normalized autocorrelation C(k) = ⟨δx(t0) δx(t0 + k dt)⟩ / ⟨δx²⟩ (last axis).

    The mean of the finite samples is removed; non-finite samples (gaps) are left out of
    every pair, and each lag is averaged over the pairs it has (the unbiased estimator),
    computed with zero-padded FFTs in O(n log n).

    Parameters
    ----------
    x : numpy.ndarray
        Samples, time along the last axis.
    max_lag : int
        Number of lags returned (0 … max_lag − 1).

    Returns
    -------
    numpy.ndarray
        C over (..., max_lag), C(0) = 1; NaN for a constant series.
    """
    x = np.asarray(x, float)
    valid = np.isfinite(x)
    n = x.shape[-1]
    mean = np.nanmean(np.where(valid, x, np.nan), axis=-1, keepdims=True)
    x0 = np.where(valid, x - mean, 0.0)
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    fx = np.fft.rfft(x0, nfft)
    fm = np.fft.rfft(valid.astype(float), nfft)
    num = np.fft.irfft(fx * np.conj(fx), nfft)[..., :max_lag]
    pairs = np.rint(np.fft.irfft(fm * np.conj(fm), nfft)[..., :max_lag])
    with np.errstate(invalid="ignore", divide="ignore"):
        acov = np.where(pairs > 0, num / pairs, np.nan)
        return acov / acov[..., :1]


def _tau_fit(c: np.ndarray, dt: float, threshold: float) -> float:
    """log C = log B − t/τ0 by least squares over lags 1 … first lag with C ≤ threshold."""
    below = np.nonzero(~(c[1:] > threshold))[0]
    if below.size == 0:
        logger.info(
            "correlator stays above %.3g up to the largest lag; fit over all lags", threshold
        )
        stop = c.size - 1
    else:
        stop = below[0] + 1
    lags = np.arange(1, stop + 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        logc = np.log(c[lags])
    ok = np.isfinite(logc)
    lags, logc = lags[ok], logc[ok]
    if lags.size == 0:
        return np.nan
    if lags.size == 1:
        return -lags[0] * dt / logc[0] if logc[0] < 0 else np.nan
    slope = np.polyfit(lags * dt, logc, 1)[0]
    return -1.0 / slope if slope < 0 else np.inf


def _tau_integral(c: np.ndarray, dt: float) -> float:
    """∫ C dt (trapezoid) from 0 to the first zero of C."""
    zero = np.nonzero(~(c > 0))[0]
    stop = zero[0] if zero.size else c.size
    if not zero.size:
        logger.info("correlator has no zero within the lags computed; integral is a lower bound")
    seg = c[: stop + 1] if zero.size else c
    seg = np.where(np.isfinite(seg), seg, 0.0)
    return float(np.sum(0.5 * (seg[1:] + seg[:-1])) * dt) if seg.size > 1 else np.nan


def _as_dataarray(series, dim: str) -> xr.DataArray:
    if isinstance(series, xr.DataArray):
        if dim not in series.dims:
            raise ValueError(f"series has no dimension {dim!r} (dims: {series.dims})")
        return series
    arr = np.asarray(series, float)
    dims = [f"series_{k}" for k in range(arr.ndim - 1)] + [dim]
    return xr.DataArray(arr, dims=dims)


def _infer_dt(da: xr.DataArray, dim: str) -> float:
    if dim not in da.coords or da.sizes[dim] < 2:
        raise ValueError("dt is needed: the series has no time coordinate to infer it from")
    t = da[dim].values
    steps = np.diff(t)
    if np.issubdtype(steps.dtype, np.timedelta64):
        steps = steps / np.timedelta64(1, "s")
    steps = np.asarray(steps, float)
    if not np.allclose(steps, steps[0], rtol=1e-6):
        raise ValueError("the time coordinate is not evenly spaced: resample it or pass dt")
    return float(steps[0])


def correlation_time(
    series,
    dt: float | None = None,
    *,
    dim: str = "time",
    method: str = "fit",
    max_lag: int | None = None,
    fit_threshold: float = float(np.exp(-1.0)),
) -> xr.Dataset:
    """Normalized correlator C(t) of a feed-in series and its correlation time τ0.

    C(t) = ⟨δP(t0) δP(t0 + t)⟩ / ⟨δP²⟩ with the mean removed (the Supplement, section
    "Correlation Time in New Renewable Power Feed-in Noise"), from :func:`correlator`. For
    the Ornstein–Uhlenbeck noise of the Supplement (label ``eq:noise``) C(t) = e^(−t/τ0).
    Two estimates of τ0 are returned:

    * ``tau0_fit``: the slope of log C(t) = log B − t/τ0, least squares over the initial
      decay, lags dt … the first lag where C ≤ `fit_threshold` (default 1/e, i.e. about
      τ0). The free intercept B absorbs white measurement noise, which lowers C at every
      lag t > 0 by the same factor.
    * ``tau0_integral``: ∫_0^{t_z} C(t) dt up to the first zero t_z of C, which equals τ0
      for an exponential and is defined for any shape of decay; it is noisier.

    Parameters
    ----------
    series : array_like or xarray.DataArray
        Feed-in power (any unit), time along the last axis, or along `dim` of a
        DataArray; other dimensions are separate series. NaN marks gaps.
    dt : float, optional
        Sampling interval (s). Inferred from an evenly spaced numeric (s) or datetime
        `dim` coordinate when omitted.
    dim : str
        Time dimension of a DataArray.
    method : {"fit", "integral"}
        Which estimate is returned as ``tau0``.
    max_lag : int, optional
        Number of lags of C computed (default a quarter of the series, at least 2).
    fit_threshold : float
        End of the fit window, 0 < fit_threshold < 1.

    Returns
    -------
    xarray.Dataset
        ``correlator`` over (..., lag) with the ``lag`` coordinate in s; ``tau0``,
        ``tau0_fit`` and ``tau0_integral`` (s) over the other dimensions.

    Raises
    ------
    ValueError
        For an unknown `method`, a bad `fit_threshold`, or no way to know `dt`.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> phi = np.exp(-0.1 / 2.0)   # OU sampled every 0.1 s with tau0 = 2 s
    >>> x = np.zeros(50_000)
    >>> for k in range(1, x.size):
    ...     x[k] = phi * x[k - 1] + np.sqrt(1 - phi**2) * rng.standard_normal()
    >>> res = correlation_time(x, 0.1)
    >>> bool(abs(float(res.tau0) - 2.0) < 0.3)
    True
    """
    meth = choice(CorrelationMethod, method, "method")
    if not 0.0 < fit_threshold < 1.0:
        raise ValueError(f"fit_threshold={fit_threshold!r} must lie in (0, 1)")
    da = _as_dataarray(series, dim)
    dt = _infer_dt(da, dim) if dt is None else float(dt)
    if not dt > 0:
        raise ValueError(f"dt={dt!r} must be positive (s)")
    da = da.transpose(..., dim)
    n = da.sizes[dim]
    max_lag = max(2, n // 4) if max_lag is None else min(int(max_lag), n)
    c = correlator(np.asarray(da.values, float), max_lag)
    lead = [d for d in da.dims if d != dim]
    tau_fit = np.full(c.shape[:-1], np.nan)
    tau_int = np.full(c.shape[:-1], np.nan)
    for idx in np.ndindex(c.shape[:-1]):
        tau_fit[idx] = _tau_fit(c[idx], dt, fit_threshold)
        tau_int[idx] = _tau_integral(c[idx], dt)
    coords = {d: da[d] for d in lead if d in da.coords}
    lag = xr.DataArray(
        np.arange(max_lag) * dt, dims="lag", attrs={"units": "s", "long_name": "time lag"}
    )
    s_attrs = {"units": "s", "long_name": "noise correlation time"}
    out = xr.Dataset(
        {
            "correlator": (
                (*lead, "lag"),
                c,
                {"units": "1", "long_name": "normalized correlator C(t)"},
            ),
            "tau0": (lead, tau_fit if meth is CorrelationMethod.FIT else tau_int, s_attrs),
            "tau0_fit": (lead, tau_fit, s_attrs),
            "tau0_integral": (lead, tau_int, s_attrs),
        },
        coords={**coords, "lag": lag},
    )
    out.attrs = {"method": meth.value, "dt": dt, "fit_threshold": fit_threshold}
    return out
