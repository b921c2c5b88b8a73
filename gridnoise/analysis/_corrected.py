"""The common-mode-corrected standardized cumulants of a store, beside the raw ones.

Nodes of one job share the noise realisation: at long τ0 every node's measured skewness
and kurtosis carry the realised noise's sampling error, the same at every node. The jobs
store the estimator that removes it (:func:`gridnoise.statistics.common_mode_corrected`:
the measured values times ρ_p(injected)/ρ_p(realised noise), ρ the long-τ0 sum over the
sources, with jackknife standard errors over realisations); :func:`corrected_cumulants`
reads it in the layout of the raw statistics.
"""

from __future__ import annotations

import logging

import numpy as np
import xarray as xr

from ._common import injected_cumulants

__all__ = ["corrected_cumulants"]

log = logging.getLogger(__name__)

_STATS = ("skewness", "kurtosis")


def corrected_cumulants(ds: xr.Dataset) -> xr.Dataset:
    """The common-mode-corrected skewness and excess kurtosis, per job and node.

    Parameters
    ----------
    ds : xarray.Dataset
        A noise store of the dataset contract with simulated statistics.

    Returns
    -------
    xarray.Dataset
        ``skewness``, ``kurtosis`` and their ``*_stderr`` (dimensionless), named as the
        raw statistics so that figures draw both alike, plus ``ratio_skewness``,
        ``ratio_kurtosis``: the applied factors ρ_p(injected)/ρ_p(realised) (corrected
        over raw). From the job's ``corrected_*`` variables; for a store written before
        them, at M = 1 only (where the factor is a3/â3 and a4/â4 at every node, exact)
        from ``noise_skewness`` and ``noise_kurtosis``, with NaN standard errors (no
        per-realisation data), NaN at M > 1.

    Notes
    -----
    At M = 1 the corrected values are the measured ones divided by the realised noise's
    â3, â4 and multiplied by the injected a3, a4, so they sit on the theory's axis; the
    universality at long τ0 (every node's a_p · sign(G1)^p) shows within their error
    bars. At M > 1 the factor uses the realised marginal cumulants of each source, not
    the realised cross-cumulants between sources (zero in expectation, not in a finite
    sample), so it removes the shared error only in part; see ``docs/validation.md``.

    Raises
    ------
    KeyError
        If the store holds no simulated statistics.
    """
    if "skewness" not in ds:
        raise KeyError("the store holds no simulated statistics (simulation: false)")
    if "corrected_skewness" in ds:
        out = xr.Dataset(
            {
                **{s: ds[f"corrected_{s}"] for s in _STATS},
                **{f"{s}_stderr": ds[f"corrected_{s}_stderr"] for s in _STATS},
            }
        )
    else:
        out = _from_mean_noise(ds)
    for s in _STATS:
        out[f"ratio_{s}"] = out[s] / ds[s]
        out[f"ratio_{s}"].attrs = {"units": "1", "long_name": f"corrected over measured {s}"}
    return out


def _from_mean_noise(ds: xr.Dataset) -> xr.Dataset:
    """Old stores: the exact M = 1 factor from the stored mean realised noise cumulants."""
    log.info("store has no corrected_* variables: correcting at M = 1 from noise_skewness")
    a3, a4 = injected_cumulants(ds)
    single = ds.n_sources == 1
    out = {}
    for stat, a in zip(_STATS, (a3, a4), strict=True):
        factor = (a / ds[f"noise_{stat}"]).where(single)
        out[stat] = ds[stat] * factor
        out[f"{stat}_stderr"] = xr.full_like(ds[stat], np.nan)
    return xr.Dataset(out)
