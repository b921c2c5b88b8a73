"""Theory engine: Green's functions and exact cumulant predictions.

- :func:`laplacian_modes` — modal decomposition (zero mode excluded), reusable;
- :func:`green_function` / :func:`green_functions` — p-particle Green's functions by a
  heat-kernel quadrature (never an O(N^p) sum);
- :func:`stationary_cumulants` — exact cumulants of the linearised swing equations
  (paper ``eq:swinglin``) under Lévy-driven OU feed-in, any tau0, inertia, damping and
  number of sources, independent or sharing a common factor (``correlation``);
  :func:`standardize` turns them into variance, skewness, kurtosis;
  :func:`common_factor_limit` — where correlated sources saturate as M -> infinity;
- :func:`frequency_cumulants`, :func:`frequency_derivative_variance`,
  :func:`flow_cumulants` — the same for frequencies (Hz, absolute) and line flows (pu);
  :func:`gaussian_exceedance`, :func:`edgeworth_exceedance`, :func:`rice_upcrossings` —
  tails and level crossings from them; ``angle_reference`` /
  :class:`AngleReference`, :func:`reference_weights` — mean or centre-of-inertia angles;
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
from ._exceedance import edgeworth_exceedance, gaussian_exceedance, rice_upcrossings
from ._functionals import (
    flow_coefficients,
    flow_cumulants,
    frequency_cumulants,
    frequency_derivative_variance,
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
from ._reference import AngleReference, reference_weights
from ._response import StateSpaceSystem, state_space_modes
from ._saturation import common_factor_limit

__all__ = [
    "AngleReference",
    "MAX_PANELS",
    "Modes",
    "StateSpaceSystem",
    "common_factor_limit",
    "damped_green_function",
    "edgeworth_exceedance",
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
    "flow_coefficients",
    "flow_cumulants",
    "frequency_cumulants",
    "frequency_derivative_variance",
    "gaussian_exceedance",
    "green_function",
    "green_functions",
    "laplacian_modes",
    "multisource_moments",
    "paper_kernel_prefactor",
    "quadrature_panels_bound",
    "reference_weights",
    "rice_upcrossings",
    "short_tau_cumulant",
    "standardize",
    "state_space_modes",
    "stationary_cumulants",
]
