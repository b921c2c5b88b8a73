"""gridnoise: stochastic power-grid dynamics swept into labelled datasets.

Subpackages (imported on demand, so that ``gridnoise grids`` answers fast):

- :mod:`gridnoise.grids` — shipped cases, MATPOWER files, synthetic graphs;
- :mod:`gridnoise.operating_point` — lossless power flow (paper ``eq:powerflow``);
- :mod:`gridnoise.network` — Laplacians, Kron reduction, network metrics;
- :mod:`gridnoise.inertia` — named inertia profiles;
- :mod:`gridnoise.noise` — feed-in noise processes;
- :mod:`gridnoise.dynamics` — the ensemble integrator;
- :mod:`gridnoise.statistics` — streaming cumulants with error bars;
- :mod:`gridnoise.theory` — Green's functions and exact cumulant predictions;
- :mod:`gridnoise.analysis` — distance decay, Berry–Esseen, agreement;
- :mod:`gridnoise.contract` — the dataset's dims and variables (units, ``long_name``);
- :mod:`gridnoise.jobs` — the sweep job kinds and ``prepare_sweep``.

Compiled kernels are cached in ``<user cache>/gridnoise/numba`` (``~/.cache/gridnoise/numba``
on Linux) unless ``NUMBA_CACHE_DIR`` names another folder.
"""

from gridnoise._cache import use_user_cache as _use_user_cache

__version__ = "0.1.0"

# numba caches the compiled kernels in the user's cache folder (``NUMBA_CACHE_DIR`` if
# set): set before any gridnoise module imports numba, and inherited by the workers
_use_user_cache()

__all__ = ["__version__"]
