"""Registry: entry-point plugins, self-listing, broken plugins reported not fatal."""

from __future__ import annotations

import sys
import textwrap

import pytest

from bt_clutter import registry
from bt_clutter.loader import load_tree


@pytest.fixture
def plugin_dist(tmp_path, monkeypatch):
    """A fake installed distribution exposing a bt_clutter.plugins entry point."""
    (tmp_path / "fake_bt_plugin.py").write_text(textwrap.dedent("""
        from py_trees.common import Status
        from bt_clutter.nodes.base import Node
        from bt_clutter.params import Param
        from bt_clutter.registry import register_node

        @register_node("fake_says", params={"word": Param(str, "hi")}, writes=("said",))
        class Says(Node):
            "Write a word to the blackboard."
            def update(self):
                self.write("said", self.params["word"])
                return Status.SUCCESS
    """))
    (tmp_path / "broken_bt_plugin.py").write_text("raise RuntimeError('plugin bug')\n")
    dist = tmp_path / "fake_bt_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-bt-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[bt_clutter.plugins]\nfake = fake_bt_plugin\nbroken = broken_bt_plugin\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_loaded", False)
    monkeypatch.setattr(registry, "_plugin_errors", [])
    yield
    for name in ("fake_bt_plugin", "broken_bt_plugin"):
        sys.modules.pop(name, None)
    registry._ENTRIES["node"].pop("fake_says", None)


def test_entry_point_plugin_registers_nodes(plugin_dist, write_tree):
    errors = registry.load_plugins()
    assert registry.get("node", "fake_says") is not None
    assert any("broken_bt_plugin" in e and "plugin bug" in e for e in errors)
    loaded = load_tree(write_tree("""
        tree: t
        root:
          sequence:
            - fake_says: {word: hello}
            - condition: {key: said, op: "==", value: hello}
    """))
    loaded.root.tick_once()
    assert loaded.root.status.value == "SUCCESS"


def test_entries_describe_themselves():
    entry = registry.get("node", "primitive")
    assert entry is not None
    assert entry.params["slot"].required
    assert entry.writes == ("last_outcome", "last_failure")
    assert entry.summary.startswith("Plan and execute")
    assert registry.get("world", "clock") is not None
    assert registry.get("primitive", "testing.scripted") is not None


def test_import_target_errors_are_messages():
    with pytest.raises(ImportError, match="expected 'package.module:Name'"):
        registry.import_target("no_colon_here")
