"""The type check: mypy over sweep/ and gridnoise's API ([tool.mypy] in pyproject.toml) is clean.

Runs in the README's test command (and so in .ci/run); ``mypy`` alone runs the same check.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _mypy(*args: str) -> subprocess.CompletedProcess:
    """mypy run from the repository root (its pyproject.toml; this checkout's packages)."""
    return subprocess.run(
        [sys.executable, "-m", "mypy", *args], cwd=ROOT, capture_output=True, text=True, timeout=900
    )


def test_the_checked_api_covers_sweep_and_every_public_package_of_gridnoise():
    files = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]["files"]
    inits = sorted(
        p.relative_to(ROOT).as_posix() for p in (ROOT / "gridnoise").glob("*/__init__.py")
    )
    assert "sweep" in files and "gridnoise/__init__.py" in files and "gridnoise/config.py" in files
    assert [p for p in inits if p not in files] == []


def test_mypy_finds_no_type_error_in_sweep_and_the_gridnoise_api():
    done = _mypy()
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Success: no issues found" in done.stdout


def test_mypy_reports_a_type_error_it_is_shown(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from sweep import Axis\n\nAxis(name=1, values=[1.0])\n", encoding="utf-8")
    done = _mypy(str(bad))  # the project's config, this file instead of its files
    assert done.returncode == 1 and 'Argument "name" to "Axis" has incompatible type' in done.stdout
