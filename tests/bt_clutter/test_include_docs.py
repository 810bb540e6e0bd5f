"""The worked `remap:` example of docs/tree-format.md loads, runs and fails as the page
says: its files are the page's, its expected message the page's ```text block."""

from __future__ import annotations

import re
from pathlib import Path

import py_trees
import pytest

from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree
from bt_clutter.yamlsrc import SourceFileError

PAGE = Path(__file__).resolve().parents[2] / "docs" / "tree-format.md"
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$", re.M | re.S)


def section() -> list[tuple[str, str | None, str]]:
    text = PAGE.read_text(encoding="utf-8")
    start = text.index("## Subtrees")
    part = text[start:text.index("\n## ", start + 1)]
    found = []
    for match in FENCE.finditer(part):
        title = re.search(r'title="([^"]+)"', match.group(2))
        found.append((match.group(1), title.group(1) if title else None, match.group(3)))
    return found


@pytest.fixture
def files(tmp_path) -> Path:
    for _, title, text in section():
        if title:
            (tmp_path / title).write_text(text, encoding="utf-8")
    return tmp_path


def test_the_page_has_the_example():
    titles = {title for _, title, _ in section() if title}
    assert {"picker.yaml", "main.yaml", "unwired.yaml"} <= titles


def test_the_remapped_include_loads_and_runs(files):
    loaded = load_tree(files / "main.yaml")
    reads = {key for info in loaded.info.values() for key in info.reads}
    writes = {key for info in loaded.info.values() for key in info.writes}
    assert "/belief" in reads and "/done" in writes and "/done" in reads
    summary = run_tree(files / "main.yaml")
    assert summary["status"] == "success", summary
    assert py_trees.blackboard.Blackboard.get("/done") is True


def test_without_the_remap_the_error_is_the_pages(files):
    with pytest.raises(SourceFileError) as info:
        load_tree(files / "unwired.yaml")
    expected = next(text for lang, title, text in section()
                    if lang == "text" and text.startswith("unwired.yaml"))
    assert [str(p) for p in info.value.problems] == [
        str(files / expected.strip())]
    fix = re.search(r"remap: (\{.*\})$", expected.strip()).group(1)
    fixed = files / "fixed.yaml"
    fixed.write_text((files / "unwired.yaml").read_text().replace(
        "scope: left}", f"scope: left, remap: {fix}}}"))
    assert load_tree(fixed).node_count == 3  # the remap the message names is the fix
