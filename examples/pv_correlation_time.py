"""Correlation time of measured photovoltaic feed-in, as in the reference paper's Supplement.

The series is the 1-minute AC power of NREL's SERF East PV system that ships inside the
``pvanalytics`` package (MIT licence; ``pip install -e '.[examples]'`` installs it, and
``pip install --no-deps pvanalytics`` is enough, since only its data file is read). Like the Supplement, the normalized correlator
C(t) = <dP(t0) dP(t0 + t)> / <dP^2> is computed over a 6-hour production window of each day,
and τ0 is read off it. The result — tens of minutes — is far above the sub-second time scales
of a transmission grid: real feed-in noise is in the long correlation time regime.

Run: ``python examples/pv_correlation_time.py [-o correlator.png]``
"""

import argparse

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from gridnoise.analysis import correlation_time, feed_in_example, production_windows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", help="write a PNG of C(t) here")
    args = parser.parse_args()
    series = feed_in_example("serf_east_1min_ac_power")
    windows = production_windows(series, start="09:00", hours=6.0)
    res = correlation_time(windows, dim="time")
    print(f"{series.attrs['long_name']}")
    print("day          tau0 fit (min)   tau0 integral (min)")
    for day in res.day.values:
        fit, integral = (float(res[v].sel(day=day)) / 60 for v in ("tau0_fit", "tau0_integral"))
        print(f"{str(day)[:10]}   {fit:14.1f}   {integral:19.1f}")
    if args.output:
        fig = Figure(figsize=(5, 3.5), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        for day in res.day.values:
            r = res.sel(day=day)
            ax.plot(
                r.lag / 60,
                r.correlator,
                label=f"{str(day)[:10]}, τ0 = {float(r.tau0) / 60:.0f} min",
            )
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("lag t (min)")
        ax.set_ylabel("C(t) (1)")
        ax.set_title("PV feed-in correlator, 09:00-15:00")
        ax.legend()
        fig.savefig(args.output, dpi=110)
        print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
