"""The example configs shipped in the package (``gridnoise example``).

The YAML files of the repository's ``configs/`` folder are package data
(``gridnoise/examples/``), so an installed gridnoise has them too: ``gridnoise example``
lists them, ``gridnoise example NAME`` writes one to the current folder.

Examples
--------
>>> "quickstart" in example_names()
True
>>> describe("quickstart")
'gridnoise quickstart: a small sweep on the IEEE 118-bus grid.'
"""

from __future__ import annotations

import re
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

__all__ = ["describe", "example_names", "example_text", "write_example"]

#: Longest description :func:`describe` gives (characters).
_WIDTH = 88


def _folder() -> Traversable:
    return files("gridnoise") / "examples"


def example_names() -> list[str]:
    """The names of the shipped configs (file stems), sorted."""
    return sorted(p.name[: -len(".yaml")] for p in _folder().iterdir() if p.name.endswith(".yaml"))


def example_text(name: str) -> str:
    """The YAML text of the shipped config ``name``.

    Raises
    ------
    ValueError
        For an unknown name; the message lists the shipped ones.
    """
    path = _folder() / f"{name.removesuffix('.yaml')}.yaml"
    if not path.is_file():
        raise ValueError(f"no example {name!r}; shipped: {', '.join(example_names())}")
    return path.read_text(encoding="utf-8")


def describe(name: str) -> str:
    """One line on the shipped config ``name``: the first sentence of its header comment,
    without parentheses, at most about 88 characters."""
    lines = []
    for line in example_text(name).splitlines():
        if not line.startswith("#"):
            break
        text = line.lstrip("#").strip()
        if not text:
            if lines:
                break
            continue
        lines.append(text)
    text = " ".join(lines)
    while re.search(r"\([^()]*\)", text):
        text = re.sub(r"\s*\([^()]*\)", "", text)
    text = re.split(r"(?<!Fig\.)(?<!Eq\.)(?<=\.)\s+(?=[A-Z`])", text, maxsplit=1)[0].replace(
        " :", ":"
    )
    if len(text) > _WIDTH:
        text = text[: _WIDTH - 1].rsplit(" ", 1)[0].rstrip(",;:") + "…"
    return text


def write_example(name: str, output: str | Path | None = None) -> Path:
    """Write the shipped config ``name`` to ``output`` (a file, or a folder to hold
    ``NAME.yaml``; default the current folder) and return the path written.

    Raises
    ------
    ValueError
        For an unknown name.
    FileExistsError
        If the file is there already (nothing is overwritten).
    """
    text = example_text(name)
    target = Path(output) if output is not None else Path.cwd()
    if target.is_dir():
        target = target / f"{name.removesuffix('.yaml')}.yaml"
    with open(target, "x", encoding="utf-8") as f:  # "x": refuse an existing file
        f.write(text)
    return target
