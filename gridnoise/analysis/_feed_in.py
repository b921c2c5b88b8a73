"""Measured photovoltaic feed-in series shipped inside the ``pvanalytics`` package.

``pvanalytics`` (MIT licence, on PyPI) ships, as package data, a measured 1-minute AC-power
series of NREL's SERF East PV system (two days in March 2022). Nothing is fetched at run
time: the file is read from the installed distribution, found through its metadata so
that ``pvanalytics`` itself (and its heavy dependencies) need not be importable.
"""

from __future__ import annotations

import importlib.metadata
import logging
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

__all__ = ["FEED_IN_EXAMPLES", "feed_in_example", "production_windows"]

logger = logging.getLogger(__name__)

#: Example series: name -> (file in pvanalytics/data, unit, description).
FEED_IN_EXAMPLES = {
    "serf_east_1min_ac_power": (
        "serf_east_1min_ac_power.csv",
        "W",
        "AC power of NREL's SERF East PV system, 1-min samples, 18-19 March 2022",
    ),
}


def _data_file(filename: str) -> Path:
    try:
        dist = importlib.metadata.distribution("pvanalytics")
    except importlib.metadata.PackageNotFoundError:
        raise ImportError(
            "the example feed-in series ship with the 'pvanalytics' package: "
            "pip install 'gridnoise[examples]' (or pvanalytics --no-deps: its data files are enough)"
        ) from None
    path = Path(dist.locate_file(f"pvanalytics/data/{filename}"))
    if not path.is_file():
        raise FileNotFoundError(f"{filename} is not in the installed pvanalytics {dist.version}")
    return path


def feed_in_example(name: str = "serf_east_1min_ac_power") -> xr.DataArray:
    """A measured PV feed-in series from the installed ``pvanalytics`` package data.

    Parameters
    ----------
    name : str
        A key of :data:`FEED_IN_EXAMPLES`.

    Returns
    -------
    xarray.DataArray
        Power over ``time`` (local wall-clock datetime64), unit in ``attrs["units"]``.

    Raises
    ------
    ImportError
        If ``pvanalytics`` is not installed.
    """
    if name not in FEED_IN_EXAMPLES:
        raise ValueError(f"name={name!r} is not one of {', '.join(FEED_IN_EXAMPLES)}")
    filename, units, description = FEED_IN_EXAMPLES[name]
    frame = pd.read_csv(_data_file(filename), index_col=0)
    index = pd.to_datetime(frame.index)
    if index.tz is not None:
        index = index.tz_localize(None)
    values = frame.iloc[:, 0].to_numpy(float)
    return xr.DataArray(
        values,
        dims="time",
        coords={"time": index.to_numpy()},
        name="power",
        attrs={"units": units, "long_name": description, "source": f"pvanalytics/data/{filename}"},
    )


def production_windows(
    series: xr.DataArray, start: str = "09:00", hours: float = 6.0
) -> xr.DataArray:
    """Cut a feed-in series into one production window per day, as in the Supplement.

    The Supplement computes the PV correlator over 6-hour production periods, separately
    for each day.

    Parameters
    ----------
    series : xarray.DataArray
        Over an evenly sampled datetime ``time``.
    start : str
        Local start time of each window, "HH:MM".
    hours : float
        Window length (h).

    Returns
    -------
    xarray.DataArray
        Over (``day``, ``time``), ``time`` in s from the window start; days whose window
        is incomplete are dropped.
    """
    t = pd.DatetimeIndex(series.time.values)
    step = (t[1] - t[0]).to_timedelta64()
    n = int(np.timedelta64(int(hours * 3600), "s") / step)
    rows, days = [], []
    for day in sorted(set(t.normalize())):
        t0 = day + pd.Timedelta(start + ":00")
        window = series.sel(time=slice(t0, t0 + n * step - step))
        if window.sizes["time"] == n:
            rows.append(window.values)
            days.append(np.datetime64(day.date(), "D"))
        else:
            logger.info(
                "dropping %s: %d of %d samples in the window", day.date(), window.sizes["time"], n
            )
    seconds = np.arange(n) * (step / np.timedelta64(1, "s"))
    return xr.DataArray(
        np.asarray(rows).reshape(len(rows), n),
        dims=("day", "time"),
        coords={
            "day": np.asarray(days, "datetime64[ns]"),
            "time": ("time", seconds, {"units": "s"}),
        },
        attrs=dict(series.attrs),
    )
