"""The tree is linted and formatted as pyproject.toml says (ruff check, ruff format).

Both run in the test command, so CI refuses a change that leaves either unclean; the ruff
version is pinned in the ``test`` extra so the formatting does not drift with releases.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TREE = ["sweep", "gridnoise", "tests", "benchmarks"]


def _ruff(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ruff", *args, *TREE],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_ruff_check_is_clean():
    p = _ruff("check", "--no-cache")
    assert p.returncode == 0, p.stdout + p.stderr


def test_ruff_format_leaves_the_tree_unchanged():
    p = _ruff("format", "--check", "--no-cache")
    assert p.returncode == 0, p.stdout + p.stderr


def test_the_format_check_sees_an_unformatted_file(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("x = {  'a':1 }\n")
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "ruff",
            "format",
            "--check",
            "--no-cache",
            "--config",
            str(ROOT / "pyproject.toml"),
            str(bad),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 1 and "bad.py" in p.stdout + p.stderr
