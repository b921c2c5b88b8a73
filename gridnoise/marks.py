"""Marks on ``gridnoise report``'s rows that do not show what they claim.

A report row gets the mark :data:`MARK` (``!``) in its ``flag`` column, with a footnote
under the table, when

- an agreement fraction is below :data:`AGREEMENT_MIN` (0.9) of the nodes within 2σ
  (:func:`agreement_flag`);
- a job's realised noise a3 or a4 is more than :data:`NOISE_SIGMAS` (3) standard errors
  from the target (:func:`noise_section`, the table of the realised noise);
- a fit is not constrained: its confidence interval is unbounded or undefined, or its
  parameter sits at a bound of the fit (:func:`fit_flag`).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

__all__ = [
    "AGREEMENT_MIN",
    "MARK",
    "NOISE_SIGMAS",
    "agreement_flag",
    "fit_flag",
    "noise_samples",
    "noise_section",
]

#: The mark of a row that does not show what it claims.
MARK = "!"
#: Agreement fractions (within 2σ) below this are marked.
AGREEMENT_MIN = 0.9
#: Realised noise this many standard errors from its target is marked.
NOISE_SIGMAS = 3.0


def agreement_flag(fraction_within) -> str:
    """:data:`MARK` for a fraction of nodes within 2σ below :data:`AGREEMENT_MIN` (or NaN)."""
    f = float(fraction_within)
    return MARK if not f >= AGREEMENT_MIN else ""


def fit_flag(value, ci_low, ci_high) -> str:
    """``"! not constrained"`` for a fitted value whose interval is unbounded or undefined.

    A value or a bound that is NaN or infinite (a flat decay fit, ℓ = ∞, whose interval
    reaches ∞; a rate at the edge of the fit's search range gives the same) is not
    constrained by the data.
    """
    bounds = np.array([float(value), float(ci_low), float(ci_high)])
    return "" if np.all(np.isfinite(bounds)) else f"{MARK} not constrained"


def _sim_config(ds: xr.Dataset):
    from gridnoise.config import ConfigError, parse_config

    text = ds.attrs.get("config")
    if not isinstance(text, str):
        return None
    try:
        cfg = parse_config(text)
    except (ConfigError, ValueError):
        return None
    return cfg if cfg.simulate else None


def noise_samples(ds: xr.Dataset) -> xr.DataArray | None:
    """Independent noise samples per job, ``M R (duration − burn_in) / τ0`` (dimensionless).

    Over ``tau0`` and ``n_sources`` (each job's M sources are independent processes,
    each decorrelating over τ0). None without a parseable simulated config.
    """
    cfg = _sim_config(ds)
    if cfg is None or "tau0" not in ds.coords or "n_sources" not in ds.coords:
        return None
    sim = cfg.simulation
    span = sim.realisations * (sim.duration - sim.burn_in)
    return ds["n_sources"].astype(float) * span / ds["tau0"].astype(float)


def noise_section(ds: xr.Dataset, a3: xr.DataArray, a4: xr.DataArray) -> list[str]:
    """The realised noise's a3, a4 against the target, per inertia and τ0 (Markdown).

    The standard errors are the near-Gaussian ``sqrt(6/n)``, ``sqrt(24/n)`` with
    :func:`noise_samples` n; heavier tails make the true errors larger, so a mark on a
    heavy-tailed noise says the realisation is off *or* the tails are heavy — either way
    the jobs' noise is not the target's. Empty without measured noise or targets.
    """
    n = noise_samples(ds)
    if (
        n is None
        or "noise_skewness" not in ds
        or a3.attrs.get("origin") not in ("attrs", "config")
        or not bool(ds["noise_skewness"].notnull().any())
    ):
        return []
    rows = []
    marked = 0
    for inertia in ds.inertia.values:
        for tau in ds.tau0.values:
            row = [str(inertia), _fmt(tau)]
            bad = 0
            for name, target, se in (
                ("noise_skewness", a3, (6.0 / n) ** 0.5),
                ("noise_kurtosis", a4, (24.0 / n) ** 0.5),
            ):
                t = float(target.sel(tau0=tau) if "tau0" in target.dims else target)
                got = ds[name].sel(inertia=inertia, tau0=tau)
                z = ((got - t) / se.sel(tau0=tau)).compute()
                far = int((abs(z) > NOISE_SIGMAS).sum())
                bad += far
                row += [_fmt(t), _range(got), f"{float(abs(z).max()):.2f}"]
            row.append(f"{bad}/{int(z.notnull().sum())}")
            row.append(MARK if bad else "")
            marked += bool(bad)
            rows.append(row)
    from gridnoise.figures import table

    head = [
        "inertia",
        "τ0 (s)",
        "target a3",
        "realised a3 (median, range)",
        "max |z|",
        "target a4",
        "realised a4 (median, range)",
        "max |z|",
        f"jobs > {NOISE_SIGMAS:g}σ",
        "flag",
    ]
    lines = [
        "## Realised noise",
        "",
        "The injected noise as the jobs realised it (mean over each job's sources), against "
        "the target; z per job with the near-Gaussian standard errors sqrt(6/n), sqrt(24/n), "
        "n = M · realisations · (duration − burn-in) / τ0 (heavier tails make them larger).",
        "",
        *table(head, rows),
        "",
    ]
    if marked:
        lines += [
            f"{MARK} some jobs' realised a3 or a4 is more than {NOISE_SIGMAS:g}σ from the "
            "target: their nodes' raw skewness and kurtosis show that realisation, not the "
            "target's. The σ are the near-Gaussian errors; a noise with jumps (a4 > 0) "
            "realises its a4 with a larger scatter, and short of the target more often than "
            "above it (its rare large jumps), so on long records a mark on a4 alone, with a "
            "realised a4 within a few per cent of the target, is what such a sample does, "
            "not a fault of the noise.",
            "",
        ]
    return lines


def _fmt(x, digits: int = 3) -> str:
    from gridnoise.figures import fmt

    return fmt(x, digits)


def _range(da: xr.DataArray) -> str:
    v = np.asarray(da.values, float)
    v = v[np.isfinite(v)]
    if not v.size:
        return "—"
    if v.size == 1:
        return _fmt(v[0])
    return f"{_fmt(np.median(v))} ({_fmt(v.min())} … {_fmt(v.max())})"
