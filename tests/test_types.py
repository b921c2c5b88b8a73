"""The type check's scope: mypy ([tool.mypy] in pyproject.toml) covers sweep/ and every
public package of gridnoise.

The check itself (``mypy``, in the ``dev`` extra) runs in ``.ci/run`` beside the test suite,
so ``pytest`` needs no type checker; this test keeps a new package from slipping out of it.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_checked_api_covers_sweep_and_every_public_package_of_gridnoise():
    files = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]["files"]
    inits = sorted(
        p.relative_to(ROOT).as_posix() for p in (ROOT / "gridnoise").glob("*/__init__.py")
    )
    assert "sweep" in files and "gridnoise/__init__.py" in files and "gridnoise/config.py" in files
    assert [p for p in inits if p not in files] == []
