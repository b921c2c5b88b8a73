"""Streaming, mergeable cumulants with error bars from batch means.

:class:`MomentAccumulator` holds, per element (e.g. per realisation and node), the
count n, the mean and the central sums M_p = Σ (x − mean)^p, p = 2, 3, 4. Blocks are
reduced by a corrected two-pass and combined with the pairwise update of Pébay (2008,
Sandia report SAND2008-6212, eqs. 3.1–3.4; Terriberry 2007 for M4), so neither raw
power sums nor a large common offset (angles θ⁰ ~ 1 rad, spreads ~ 1e-4) cost
precision. Accumulators of different realisations, chunks or jobs merge exactly.

:class:`BatchStatistics` adds standard errors from batch means, for samples that are
correlated in time over ~τ0; :class:`BatchFractions` the same for event fractions
and rates (exceedances, level crossings). :func:`common_mode_corrected` divides a job's
per-node cumulants by those its realised noise implies (the shared sampling error of all
nodes), with delete-one-realisation jackknife errors.
"""

from ._batch import BatchStatistics
from ._common_mode import common_mode_corrected, leave_one_out, realised_standardized
from ._fractions import BatchFractions
from ._moments import MomentAccumulator

__all__ = [
    "BatchFractions",
    "BatchStatistics",
    "MomentAccumulator",
    "common_mode_corrected",
    "leave_one_out",
    "realised_standardized",
]
