"""Analyses of a sweep store: distance decay, Berry–Esseen convergence, agreement, τ0,
the most non-Gaussian lines and nodes, the common-mode-corrected cumulants.

Every function takes a dataset of the sweep contract (``xarray.open_zarr(store)``, lazily
dask-backed, or in memory) and returns an ``xarray.Dataset``.
"""

from ._agreement import agreement
from ._berry_esseen import berry_esseen, participation_number
from ._common import NodeClass, Source, as_variables, config_of, injected_cumulants, ols
from ._corrected import corrected_cumulants
from ._correlation import CorrelationMethod, correlation_time, correlator
from ._decay import Metric, distance_decay, fit_exponential_decay
from ._feed_in import FEED_IN_EXAMPLES, feed_in_example, production_windows
from ._observables import Ranking, flow_distance_decay, most_non_gaussian
from ._saturation import common_factor, saturation_fit
from ._synthetic import synthetic_dataset

__all__ = [
    "FEED_IN_EXAMPLES",
    "CorrelationMethod",
    "Metric",
    "NodeClass",
    "Ranking",
    "Source",
    "agreement",
    "as_variables",
    "berry_esseen",
    "common_factor",
    "config_of",
    "corrected_cumulants",
    "correlation_time",
    "correlator",
    "distance_decay",
    "feed_in_example",
    "fit_exponential_decay",
    "flow_distance_decay",
    "injected_cumulants",
    "ols",
    "most_non_gaussian",
    "participation_number",
    "production_windows",
    "saturation_fit",
    "synthetic_dataset",
]
