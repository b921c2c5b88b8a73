"""Checks the CLI tests share: a user's mistake is one line on stderr, nothing written."""

from __future__ import annotations

from pathlib import Path


def files_under(root: Path) -> list[str]:
    """Every file and folder below ``root``, relative, sorted (what a command wrote)."""
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def one_error_line(capsys) -> str:
    """The one stderr line ``gridnoise: error: ...`` of the last command, no traceback."""
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("gridnoise: error: "), err
    assert "Traceback" not in err
    return lines[0]
