"""README links: every image and every relative link points at a file of the checkout
(a figure removed from docs/figures/ until it is redrawn must leave the README too), and
every figure it shows is one `python -m gridnoise.docs` draws."""

from __future__ import annotations

import re
from pathlib import Path

from gridnoise.docs import FIGURES

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: Markdown links and images, ``[text](target)`` / ``![alt](target)``
LINK = re.compile(r"(!?)\[[^\]]*\]\(([^)\s]+)\)")


def _relative_links(text: str = README) -> list[tuple[bool, str]]:
    """(is an image, path) of every link that is not a URL or an anchor."""
    out = []
    for bang, target in LINK.findall(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL or an anchor
        out.append((bang == "!", target.split("#", 1)[0]))
    return out


def test_every_relative_link_and_image_of_the_readme_exists():
    links = _relative_links()
    assert any(image for image, _ in links), "the README shows no figure"
    missing = [t for _, t in links if not (ROOT / t).exists()]
    assert missing == []


def test_every_figure_the_readme_shows_is_drawn_by_the_docs_command():
    shown = {Path(t).name for image, t in _relative_links() if image and "docs/figures/" in t}
    assert shown <= {f.name for f in FIGURES}


def test_the_link_parser_sees_images_links_and_skips_urls():
    text = "![](docs/figures/a.png) [cfg](configs/b.yaml#top) [w](https://x.org/c.png) [s](#d)"
    assert _relative_links(text) == [(True, "docs/figures/a.png"), (False, "configs/b.yaml")]
