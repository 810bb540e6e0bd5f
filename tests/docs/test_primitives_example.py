"""docs/primitives.md shows the example files as they are in docs/examples."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import py_trees
import pytest

from bt_clutter.runner import run_tree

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


@pytest.mark.sim
def test_the_arm_example_pushes_a_brick_on_the_tabletop(monkeypatch: pytest.MonkeyPatch) -> None:
    """``arm_push.PushX`` through the real ArmRobot: brick 0 ends further along +X."""
    monkeypatch.syspath_prepend(str(EXAMPLES))
    beliefs: list[Any] = []

    def keep_belief(tick: int, loaded: Any) -> None:
        belief = py_trees.blackboard.Blackboard.storage.get("/belief")
        if belief is not None and (not beliefs or belief is not beliefs[-1]):
            beliefs.append(belief)

    summary = run_tree(EXAMPLES / "push_one.yaml", on_tick=keep_belief)
    assert summary["status"] == "success", summary["reason"]
    assert summary["primitives"]["push"]["successes"] == 1
    before, after = beliefs[0].brick(0).centroid, beliefs[-1].brick(0).centroid
    assert len(beliefs) == 2
    assert 0.01 < after[0] - before[0] < 0.06, (before, after)
