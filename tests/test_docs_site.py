"""The documentation site: user docs and docstrings speak of the software (no issue
numbers, no development diary), the API reference covers every public module, every page
is in the site, and the site builds with warnings as errors (``sphinx-build -W``)."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import io
import re
import subprocess
import sys
import tokenize
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: an issue reference ("issue 13", "issue #13", "#13") or a line of a session diary
DIARY = re.compile(
    r"\bissues? ?#?\d+|(?<![\w/&#])#\d{1,3}\b"
    r"|\b(?:this|that|the earlier|a later|first|second|third|fourth|fifth|sixth|seventh)"
    r" session\b",
    flags=re.I,
)
#: public modules kept only so that old imports work; their API is documented where it lives
SHIMS = {"gridnoise.job", "gridnoise.disturbance"}


def _user_pages() -> list[Path]:
    """README and the site's pages (docs/_pending/ and the build excluded)."""
    pages = [p for p in DOCS.rglob("*.md") if not p.relative_to(DOCS).parts[0].startswith("_")]
    return [ROOT / "README.md", *sorted(pages)]


def _prose_of_python(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every docstring and comment of a Python file."""
    source = path.read_text(encoding="utf-8")
    out: set[tuple[int, str]] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                out.add((node.body[0].lineno, doc))
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            if isinstance(node.value.value, str):  # attribute docstrings
                out.add((node.lineno, node.value.value))
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            out.add((tok.start[0], tok.string))
    return sorted(out)


def _diary(text: str) -> list[str]:
    return [m.group(0) for m in DIARY.finditer(text)]


def test_the_diary_pattern_sees_issue_numbers_and_sessions_not_anchors_or_colours():
    assert _diary("issue 13, issue #12, Issues 3; see #14 style; the seventh session") == [
        "issue 13",
        "issue #12",
        "Issues 3",
        "#14",
        "seventh session",
    ]
    assert _diary("[x](#grids) pydata/xarray#10965 colour #1f77b4 '# 1' session fixture") == []


@pytest.mark.parametrize("page", _user_pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_issue_number_or_session_diary_in_the_user_docs(page):
    assert _diary(page.read_text(encoding="utf-8")) == []


def test_no_issue_number_or_session_diary_in_docstrings_and_comments():
    found = [
        f"{path.relative_to(ROOT)}:{line}: {hit}"
        for package in ("gridnoise", "sweep")
        for path in sorted((ROOT / package).rglob("*.py"))
        for line, text in _prose_of_python(path)
        for hit in _diary(text)
    ]
    assert found == []


def test_the_prose_reader_sees_docstrings_and_comments(tmp_path):
    path = tmp_path / "m.py"
    path.write_text('"""Module, issue 1."""\n\n\ndef f():\n    """Issue #2."""\n    x = 1  # #3\n')
    hits = [h for _, text in _prose_of_python(path) for h in _diary(text)]
    assert sorted(hits) == ["#3", "Issue #2", "issue 1"]


def _public_modules() -> list[str]:
    """Every importable public module of gridnoise and sweep that has an ``__all__``."""
    names = []
    for package in ("gridnoise", "sweep"):
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if any(p.startswith("_") for p in parts):
                continue
            name = ".".join(parts)
            if name not in SHIMS and hasattr(importlib.import_module(name), "__all__"):
                names.append(name)
    return names


def test_the_api_reference_documents_every_public_module():
    documented = set()
    for page in (DOCS / "api").glob("*.rst"):
        documented |= set(re.findall(r"^\.\. automodule:: (\S+)$", page.read_text(), re.M))
    assert documented == set(_public_modules())
    index = (DOCS / "api" / "index.md").read_text()
    listed = set(re.findall(r"^([a-z_.]+)$", index, flags=re.M))
    assert listed == documented


def test_every_page_of_docs_is_in_the_site():
    toctrees = "\n".join(
        block
        for page in _user_pages()[1:]
        for block in re.findall(r"```\{toctree\}(.*?)```", page.read_text(), re.S)
    )
    entries = set(re.findall(r"^([\w/.-]+)$", toctrees, flags=re.M))
    pages = {p.relative_to(DOCS).with_suffix("").as_posix() for p in _user_pages()[1:]}
    assert pages - {"index"} <= entries


def test_the_test_extra_needs_no_linter_and_ci_runs_the_checks():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = extras["optional-dependencies"]
    names = {re.split(r"[<>=\[ ]", d)[0].lower() for d in extras["test"]}
    assert names.isdisjoint({"ruff", "mypy", "pvanalytics", "scikit-image", "statsmodels"})
    assert {"ruff", "mypy"} <= {re.split(r"[<>=\[ ]", d)[0] for d in extras["dev"]}
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install -e '.[test,dev,docs,examples]'" in ci
    for check in ("pytest", "ruff format --check", "ruff check", "mypy", "gridnoise.docs --check"):
        assert check in ci, check
    assert "sphinx-build -W" in ci


def test_docstring_bars_are_escaped_outside_literals():
    pytest.importorskip("sphinx")  # docs/conf.py defines a Sphinx directive
    spec = importlib.util.spec_from_file_location("gridnoise_docs_conf", DOCS / "conf.py")
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    lines = ["|x| < 2 and ``|y|``", "    >>> abs(-1) | 0", "| a | b |", "Example::", "", "  |z|"]
    conf._plain_bars(None, "function", "f", None, {}, lines)
    assert lines == [r"\|x\| < 2 and ``|y|``", "    >>> abs(-1) | 0", "| a | b |"] + lines[3:]


@pytest.mark.slow  # imports every module; .ci/run builds the site on every run
def test_the_documentation_builds_with_warnings_as_errors(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    p = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
        + [str(DOCS), str(tmp_path / "html")],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert (tmp_path / "html" / "api" / "gridnoise.config.html").is_file()
