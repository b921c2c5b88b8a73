"""Where gridnoise keeps its compiled kernels: numba's cache in the user's cache folder.

numba writes a ``cache=True`` kernel's machine code next to its source by default, in
the package's ``__pycache__`` folders: lost when the package is reinstalled and refused
where ``site-packages`` is read-only. :func:`use_user_cache` points numba at
``<user cache>/gridnoise/numba`` instead (``~/.cache/gridnoise/numba`` on Linux, the
platform's cache folder elsewhere), unless the user has chosen a folder with
``NUMBA_CACHE_DIR``. It sets the environment variable, so the processes gridnoise
starts (dask workers, job children) inherit it; ``import gridnoise`` calls it, before
any gridnoise module imports numba.

This module imports neither numba nor numpy.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["numba_cache_dir", "use_user_cache"]

ENV = "NUMBA_CACHE_DIR"


def _user_cache_root() -> Path:
    """The platform's per-user cache folder (``platformdirs.user_cache_dir``)."""
    try:
        from platformdirs import user_cache_dir
    except ImportError:  # pragma: no cover - platformdirs is a dependency
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        return Path(base) / "gridnoise"
    return Path(user_cache_dir("gridnoise", appauthor=False))


def numba_cache_dir() -> Path:
    """The folder numba caches compiled kernels in: ``NUMBA_CACHE_DIR`` if set, else
    ``<user cache>/gridnoise/numba``."""
    chosen = os.environ.get(ENV)
    return Path(chosen) if chosen else _user_cache_root() / "numba"


def use_user_cache() -> Path:
    """Set ``NUMBA_CACHE_DIR`` to :func:`numba_cache_dir` unless the user set it.

    Returns the folder. Where numba is already imported, its configuration is reloaded,
    so the kernels gridnoise defines from now on cache there.
    """
    folder = numba_cache_dir()
    if not os.environ.get(ENV):
        os.environ[ENV] = str(folder)
        config = sys.modules.get("numba.core.config")
        if config is not None:
            config.reload_config()
    return folder
