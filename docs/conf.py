"""Sphinx configuration of the gridnoise documentation.

Build (warnings are errors, as in ``.ci/run``)::

    pip install -e '.[docs]'
    sphinx-build -W -b html docs docs/_build/html
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's gridnoise and sweep, installed or not

import re  # noqa: E402

from docutils import nodes  # noqa: E402
from sphinx.util.docutils import SphinxDirective  # noqa: E402

import gridnoise  # noqa: E402

project = "gridnoise"
author = "gridnoise developers"
copyright = "gridnoise developers, MIT licence"
release = version = gridnoise.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # numpydoc-style sections (Parameters, Returns, …)
    "sphinx.ext.mathjax",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build"]

myst_enable_extensions = ["colon_fence", "dollarmath"]
# ```mermaid fences (drawn by GitHub) are shown as their source here: no JavaScript, no network
myst_fence_as_directive = ["mermaid"]
myst_heading_anchors = 3  # GitHub-style anchors, so page.md#a-heading links resolve

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_preserve_defaults = True
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False

html_theme = "alabaster"
html_title = f"gridnoise {release}"
html_static_path: list[str] = []
# parameter types as plain text: numpydoc's "ndarray, shape (N,)" is not a cross-reference
napoleon_use_param = False
napoleon_use_keyword = False

# Two classes have a ``shape`` attribute, so a parameter type "ndarray, shape (N,)" finds two
# targets for the word "shape"; such words are plain text, not references.
suppress_warnings = ["ref.python"]

#: ``...`` literals and `...` roles, inside which a bar stays as written
_LITERAL = re.compile(r"(``.+?``|:?[\w:]*`[^`]+`_?)")


def _escape_bars(line: str) -> str:
    """``|x|`` in prose is an absolute value, not a reST substitution: escape its bars."""
    parts = _LITERAL.split(line)
    return "".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))


def _plain_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Escape the bars of a docstring's prose; tables, literal blocks and doctests stay."""
    literal_indent = None
    for k, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if stripped.startswith(("| ", "+-", "+=", ">>>", "...")) or "|" not in line:
            pass
        else:
            lines[k] = _escape_bars(line)
        if stripped.endswith("::"):
            literal_indent = indent


class _MermaidSource(SphinxDirective):
    """A mermaid diagram as a literal block of its source."""

    has_content = True

    def run(self):
        text = "\n".join(self.content)
        return [nodes.literal_block(text, text)]


def setup(app):
    app.connect("autodoc-process-docstring", _plain_bars)
    app.add_directive("mermaid", _MermaidSource)
