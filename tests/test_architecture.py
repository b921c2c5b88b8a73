"""The import graph of `gridnoise` and `sweep`: no cycles, no private modules across packages.

Every ``import`` and ``from ... import`` statement of every module is read with :mod:`ast`
(relative imports resolved, imports inside functions and ``if TYPE_CHECKING:`` blocks
included: each is a dependency of the module), and

- no two modules depend on each other, directly or through others (a cycle);
- a module imports a private module (a ``_name`` component) only from its own package:
  ``gridnoise.report`` may not import ``gridnoise.analysis._common``, while
  ``gridnoise.analysis._decay`` may;
- ``sweep`` never imports ``gridnoise`` (the one direction of dependency).
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gridnoise", "sweep")


def module_files(root: Path, packages=PACKAGES) -> dict[str, Path]:
    """``{dotted module name: file}`` of every module of ``packages`` under ``root``."""
    out = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _package_of(name: str, path: Path) -> str:
    """The package a module's relative imports start from (itself for an ``__init__``)."""
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def imports_of(name: str, path: Path, modules) -> set[str]:
    """Dotted names of everything module ``name`` imports (known modules where resolvable).

    ``from P import x`` counts as an import of ``P.x`` when that is a module, else of ``P``.
    """
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(name, path).split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if sub in modules else target)
    return found


def import_graph(root: Path = ROOT, packages=PACKAGES) -> dict[str, set[str]]:
    """``{module: modules of the packages it imports}``, plus unresolved external names."""
    modules = module_files(root, packages)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles: strongly connected components of more than one module (Tarjan),
    and modules importing themselves, each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v] & graph.keys()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _private_owner(target: str) -> str | None:
    """The package a private module belongs to (``a.b._c.d`` -> ``a.b``), None if public."""
    parts = target.split(".")
    for k, part in enumerate(parts):
        if part.startswith("_") and not part.startswith("__"):
            return ".".join(parts[:k])
    return None


def private_imports(root: Path = ROOT, packages=PACKAGES) -> list[str]:
    """``"importer -> target"`` for each private module imported from outside its package."""
    modules = module_files(root, packages)
    out = []
    for name, path in modules.items():
        own = _package_of(name, path)
        for target in sorted(imports_of(name, path, modules)):
            owner = _private_owner(target)
            if owner is not None and owner.split(".")[0] in packages and owner != own:
                out.append(f"{name} -> {target}")
    return sorted(out)


# ------------------------------------------------------------------------ the rules


def test_no_import_cycle_between_modules():
    found = cycles(import_graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_no_private_module_is_imported_from_another_package():
    found = private_imports()
    assert not found, "private modules imported across packages: " + "; ".join(found)


def test_sweep_never_imports_gridnoise():
    graph = import_graph()
    found = sorted(
        f"{name} -> {target}"
        for name, targets in graph.items()
        if name.split(".")[0] == "sweep"
        for target in targets
        if target.split(".")[0] == "gridnoise"
    )
    assert not found, "sweep must not depend on gridnoise: " + "; ".join(found)


# ---------------------------------------------------------- the walker on a known tree


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
    return tmp_path


def test_the_walker_finds_cycles_through_relative_and_function_level_imports(tmp_path):
    root = _tree(
        tmp_path,
        {
            "pkg/__init__.py": "from .a import f\n",
            "pkg/a.py": "from . import b\n\ndef f():\n    return b\n",
            "pkg/b.py": "def g():\n    from .sub import c\n    return c\n",
            "pkg/sub/__init__.py": "",
            "pkg/sub/c.py": "from ..a import f\n",
            "pkg/d.py": "import pkg.b\n",
        },
    )
    graph = import_graph(root, ("pkg",))
    assert graph["pkg"] == {"pkg.a"}
    assert graph["pkg.b"] == {"pkg.sub.c"}
    assert graph["pkg.d"] == {"pkg.b"}
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.sub.c"]]


def test_the_walker_refuses_private_modules_only_across_packages(tmp_path):
    root = _tree(
        tmp_path,
        {
            "pkg/__init__.py": "from ._impl import x\nfrom .sub._hidden import y\n",
            "pkg/_impl.py": "x = 1\n",
            "pkg/user.py": "from pkg._impl import x\n",
            "pkg/sub/__init__.py": "from ._hidden import y\n",
            "pkg/sub/_hidden.py": "y = 2\n",
            "pkg/sub/peer.py": "def h():\n    from pkg._impl import x\n    return x\n",
            "other/__init__.py": "from pkg.sub import _hidden\n",
        },
    )
    assert private_imports(root, ("pkg", "other")) == [
        "other -> pkg.sub._hidden",
        "pkg -> pkg.sub._hidden",
        "pkg.sub.peer -> pkg._impl",
    ]
