"""Network Laplacians, Kron reduction, spectra and resistance metrics.

The linearised swing equations (paper ``eq:swinglin``) couple the buses through the
weighted Laplacian ``L`` defined under ``eq:swinglin``,
``L_ij = -B_ij cos(theta_i - theta_j)`` for ``i != j`` and ``L_ii = -sum_{j != i} L_ij``.
This package builds such matrices from edge lists, reduces them onto a bus subset
(Kron reduction, a Schur complement), counts their negative eigenvalues reliably,
summarises their spectrum and computes the graph metrics in which the paper's
results are phrased (hop distances, resistance distance, resistance centrality,
Kirchhoff index, and the identity ``eq:grth`` between them and ``L^+``).

- :mod:`._laplacian` — :func:`laplacian`, :func:`edge_list`, :func:`kron_reduce`;
- :mod:`._spectra` — :func:`count_negative_eigenvalues`, :func:`extreme_eigenvalues`;
- :mod:`._distances` — :func:`connected_components`, :func:`is_connected`,
  :func:`hop_distances`, :func:`nearest_source_distance`;
- :mod:`._resistance` — :class:`LaplacianSolver`, :func:`laplacian_pseudoinverse`,
  :func:`pseudoinverse_diagonal`, :func:`resistance_distance`,
  :func:`resistance_centrality`, :func:`kirchhoff_index`, :func:`green_from_metrics`.

Weights and matrix entries are in per unit of the case's power base (pu, i.e. pu
power per radian of angle difference); every function is a pure function of its
array arguments. Bus indices are positions ``0 .. N-1`` in the case's bus order.
"""

from ._checks import SOLVE_BLOCK as SOLVE_BLOCK
from ._distances import connected_components, hop_distances, is_connected, nearest_source_distance
from ._laplacian import edge_list, kron_reduce, laplacian
from ._resistance import PSEUDOINVERSE_MAX_NODES as PSEUDOINVERSE_MAX_NODES
from ._resistance import (
    LaplacianSolver,
    green_from_metrics,
    kirchhoff_index,
    laplacian_pseudoinverse,
    pseudoinverse_diagonal,
    resistance_centrality,
    resistance_distance,
)
from ._spectra import DENSE_INERTIA_MAX_NODES as DENSE_INERTIA_MAX_NODES
from ._spectra import DENSE_SPECTRUM_MAX_NODES as DENSE_SPECTRUM_MAX_NODES
from ._spectra import count_negative_eigenvalues, extreme_eigenvalues

# The size thresholds of the dense and blocked routes (DENSE_*, PSEUDOINVERSE_MAX_NODES,
# SOLVE_BLOCK) are importable
# from here as before, not part of __all__; the modules that define them read them.

__all__ = [
    "LaplacianSolver",
    "connected_components",
    "count_negative_eigenvalues",
    "edge_list",
    "extreme_eigenvalues",
    "green_from_metrics",
    "hop_distances",
    "is_connected",
    "kirchhoff_index",
    "kron_reduce",
    "laplacian",
    "laplacian_pseudoinverse",
    "nearest_source_distance",
    "pseudoinverse_diagonal",
    "resistance_centrality",
    "resistance_distance",
]
