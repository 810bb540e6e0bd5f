"""docs/primitives.md shows the example files as they are in docs/examples."""

from __future__ import annotations

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parents[2] / "docs"
EXAMPLES = DOCS / "examples"
FENCE = re.compile(r'^```\w+ title="([^"]+)"\n(.*?)^```\s*$', re.M | re.S)
SOURCES = {"arm_push.py": EXAMPLES / "arm_push.py"}


def test_every_file_the_page_shows_is_the_example_file() -> None:
    page = (DOCS / "primitives.md").read_text(encoding="utf-8")
    shown = dict(FENCE.findall(page))
    assert set(shown) == {"nudge_plugin/nudge.py", "trees/nudge.yaml", "tests/test_nudge.py",
                          "pyproject.toml", "arm_push.py"}
    for title, text in shown.items():
        source = SOURCES.get(title, EXAMPLES / "nudge_plugin" / title)
        assert text == source.read_text(encoding="utf-8"), f"{title} differs from {source}"
