"""Packaging: every third-party import of the packages is a declared dependency, the
licence file matches pyproject, and the notebook's needs are in the `notebooks` extra."""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]


def _names(requirement: str) -> set[str]:
    """The distribution a requirement names, and those its extras pull in (dask[distributed])."""
    head = re.split(r"[\s<>=!;~]", requirement, maxsplit=1)[0]
    base, _, extras = head.partition("[")
    return {
        n.strip().lower().replace("_", "-")
        for n in [base, *extras.rstrip("]").split(",")]
        if n.strip()
    }


def _imports(package: str) -> set[str]:
    found = set()
    for path in (REPO / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - {"gridnoise", "sweep", "__future__"}


def test_every_third_party_import_is_declared():
    declared = set().union(*map(_names, PROJECT["dependencies"]))
    for extra in PROJECT["optional-dependencies"].values():
        declared |= set().union(*map(_names, extra))
    dists = packages_distributions()
    missing = {}
    for module in sorted(_imports("gridnoise") | _imports("sweep")):
        names = {d.lower().replace("_", "-") for d in dists.get(module, [module])}
        if not names & declared:
            missing[module] = sorted(names)
    assert not missing, f"imported but not declared in pyproject.toml: {missing}"


def test_licence_file_matches_pyproject():
    assert PROJECT["license"]["text"] == "MIT"
    assert (REPO / "LICENSE").read_text().startswith("MIT License")


def test_notebooks_extra_has_what_the_notebook_needs():
    extra = set().union(*map(_names, PROJECT["optional-dependencies"]["notebooks"]))
    assert {"jupyterlab", "nbconvert", "ipykernel"} <= extra
