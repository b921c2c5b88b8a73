"""Theory engine: Green's functions and exact cumulant predictions.

- :func:`laplacian_modes` — modal decomposition (zero mode excluded), reusable;
- :func:`green_function` / :func:`green_functions` — p-particle Green's functions by a
  heat-kernel quadrature (never an O(N^p) sum);
- :func:`stationary_cumulants` — exact cumulants of the linearised swing equations
  (paper ``eq:swinglin``) under Lévy-driven OU feed-in, any tau0, inertia, damping and
  number of sources; :func:`standardize` turns them into variance, skewness, kurtosis;
- ``eq_*`` — the reference paper's closed forms as published (named by equation label);
  :func:`short_tau_cumulant`, :func:`multisource_moments` — correct forms where the
  printed ones differ (``docs/theory.md``);
- :data:`MAX_PANELS` — the most quadrature panels a Green's function may need.
"""

from ._exact import (
    damped_green_function,
    quadrature_panels_bound,
    standardize,
    stationary_cumulants,
)
from ._green import green_function, green_functions
from ._limits import multisource_moments, paper_kernel_prefactor, short_tau_cumulant
from ._modes import Modes, laplacian_modes
from ._published import (
    eq_grth,
    eq_kurtosis_coupled,
    eq_kurts,
    eq_moments,
    eq_moments_SM,
    eq_momentsM,
    eq_skew,
    eq_skew_coupled,
    eq_skewness,
    eq_variance,
    eq_varshort,
)
from ._quadrature import MAX_PANELS
from ._response import StateSpaceSystem, state_space_modes

__all__ = [
    "MAX_PANELS",
    "Modes",
    "StateSpaceSystem",
    "damped_green_function",
    "eq_grth",
    "eq_kurtosis_coupled",
    "eq_kurts",
    "eq_moments",
    "eq_moments_SM",
    "eq_momentsM",
    "eq_skew",
    "eq_skew_coupled",
    "eq_skewness",
    "eq_variance",
    "eq_varshort",
    "green_function",
    "green_functions",
    "laplacian_modes",
    "multisource_moments",
    "paper_kernel_prefactor",
    "quadrature_panels_bound",
    "short_tau_cumulant",
    "standardize",
    "state_space_modes",
    "stationary_cumulants",
]
