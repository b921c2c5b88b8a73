"""Links of the README and of the documentation pages: every image and every relative link
points at a file of the checkout (a figure removed from docs/figures/ until it is redrawn
must leave the pages too), every ``page.md#anchor`` names a heading of that page, and every
figure shown is one `python -m gridnoise.docs` draws."""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

from gridnoise.docs import FIGURES

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: the README, the changelog and every page of the documentation site (not docs/_pending/)
PAGES = [ROOT / "README.md", ROOT / "CHANGELOG.md"] + sorted(
    p for p in (ROOT / "docs").rglob("*.md") if not p.relative_to(ROOT / "docs").parts[0][0] == "_"
)
#: Markdown links and images, ``[text](target)`` / ``![alt](target)``
LINK = re.compile(r"(!?)\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", flags=re.M | re.S)
CODE_SPAN = re.compile(r"`[^`\n]+`")


def _relative_links(text: str = README) -> list[tuple[bool, str]]:
    """(is an image, target) of every link that is not a URL, outside code blocks and code
    spans; the target keeps its ``#anchor``."""
    out = []
    for bang, target in LINK.findall(CODE_SPAN.sub("", FENCE.sub("", text))):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):
            continue  # a URL
        out.append((bang == "!", target))
    return out


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading (and MyST's with ``myst_heading_anchors``)."""
    text = re.sub(r"[`*_]", "", heading.strip()).lower()
    text = "".join(c for c in text if c in " -" or unicodedata.category(c)[0] in "LN")
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    headings = re.findall(r"^#{1,6} (.+)$", FENCE.sub("", page.read_text(encoding="utf-8")), re.M)
    return {_slug(h) for h in headings}


def _broken(page: Path) -> list[str]:
    """The links of ``page`` whose file is missing or whose anchor names no heading."""
    bad = []
    for _, target in _relative_links(page.read_text(encoding="utf-8")):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(target)
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            bad.append(target)
    return bad


def test_every_relative_link_and_image_of_the_readme_exists():
    links = _relative_links()
    assert any(image for image, _ in links), "the README shows no figure"
    assert any(t.startswith("docs/") and t.endswith(".md") for _, t in links)
    assert _broken(ROOT / "README.md") == []


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_link_of_a_documentation_page_resolves(page):
    assert _broken(page) == []


def test_every_figure_the_pages_show_is_drawn_by_the_docs_command():
    drawn = {f.name for f in FIGURES}
    for page in PAGES:
        shown = {
            Path(t).name
            for image, t in _relative_links(page.read_text(encoding="utf-8"))
            if image and "figures/" in t
        }
        assert shown <= drawn, page


def test_the_link_parser_sees_images_links_and_skips_urls():
    text = (
        "![](docs/figures/a.png) [cfg](configs/b.yaml#top) [w](https://x.org/c.png) [s](#d)\n"
        "```python\nx = [a](not/a/link)\n```\n`exp[a](t)` in code"
    )
    assert _relative_links(text) == [
        (True, "docs/figures/a.png"),
        (False, "configs/b.yaml#top"),
        (False, "#d"),
    ]


def test_a_link_to_a_missing_heading_or_file_is_broken(tmp_path):
    (tmp_path / "a.md").write_text("# Title\n\n## What is checked before a run\n")
    page = tmp_path / "b.md"
    page.write_text(
        "[ok](a.md#what-is-checked-before-a-run) [top](a.md#title) [self](#here)\n"
        "[gone](a.md#what-is-checked) [missing](c.md)\n\n## Here\n"
    )
    assert _broken(page) == ["a.md#what-is-checked", "c.md"]


def test_headings_get_githubs_anchors():
    assert _slug("5. Scale to a cluster") == "5-scale-to-a-cluster"
    assert _slug("Berry–Esseen under correlated sources") == "berryesseen-under-correlated-sources"
    assert _slug("The `gridnoise config` command") == "the-gridnoise-config-command"
