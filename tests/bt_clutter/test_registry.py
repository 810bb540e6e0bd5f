"""Registry: entry-point plugins, lazy manifests, duplicates, broken plugins reported."""

from __future__ import annotations

import importlib
import sys
import textwrap

import pytest

from bt_clutter import registry
from bt_clutter.loader import load_tree
from bt_clutter.registry import DuplicateEntryError, Entry, Registry
from bt_clutter.yamlsrc import SourceFileError

SAYS = """
from py_trees.common import Status
from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.registry import register_node

@register_node("fake_says", params={{"word": Param(str, "hi")}}, writes=("said",))
class Says(Node):
    "Write a word to the blackboard ({who})."
    def update(self):
        self.write("said", self.params["word"])
        return Status.SUCCESS
"""


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """Fake plugin modules on sys.path; returns a function making a registry of them."""
    (tmp_path / "fake_bt_plugin.py").write_text(textwrap.dedent(SAYS.format(who="a")))
    (tmp_path / "fake_bt_twin.py").write_text(textwrap.dedent(SAYS.format(who="b")))
    (tmp_path / "broken_bt_plugin.py").write_text("raise RuntimeError('plugin bug')\n")
    (tmp_path / "lazy_bt_plugin.py").write_text(textwrap.dedent("""
        PLUGIN = {"lazy_bt_heavy": {"node": ["fake_heavy"]},
                  "lazy_bt_missing": {"node": ["fake_missing"]},
                  "lazy_bt_liar": {"node": ["fake_promised"]}}
    """))
    (tmp_path / "lazy_bt_heavy.py").write_text(textwrap.dedent("""
        from py_trees.common import Status
        from bt_clutter.nodes.base import Node
        from bt_clutter.registry import register_node

        @register_node("fake_heavy")
        class Heavy(Node):
            "Imported only when a tree names it."
            def update(self):
                return Status.SUCCESS
    """))
    (tmp_path / "lazy_bt_missing.py").write_text("import no_such_dependency_xyz\n")
    (tmp_path / "lazy_bt_liar.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    names = ("fake_bt_plugin", "fake_bt_twin", "broken_bt_plugin", "lazy_bt_plugin",
             "lazy_bt_heavy", "lazy_bt_missing", "lazy_bt_liar")

    def make(*specs: tuple[str, str]) -> Registry:
        reg = Registry.from_entry_points()
        for name, spec in specs:
            reg.add_plugin(name, spec)
        return reg

    yield make
    for name in names:
        sys.modules.pop(name, None)
        registry._DECLARED.pop(name, None)


def test_entry_point_distribution_registers_nodes(tmp_path, monkeypatch, plugins, write_tree):
    dist = tmp_path / "fake_bt_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-bt-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[bt_clutter.plugins]\nfake = fake_bt_plugin\nbroken = broken_bt_plugin\n")
    importlib.invalidate_caches()
    reg = Registry.from_entry_points()
    entry = reg.get("node", "fake_says")
    assert entry is not None and entry.plugin == "fake"
    assert any("broken" in e and "plugin bug" in e for e in reg.errors)
    loaded = load_tree(write_tree("""
        tree: t
        root:
          sequence:
            - fake_says: {word: hello}
            - condition: {key: said, op: "==", value: hello}
    """), registry=reg)
    loaded.root.tick_once()
    assert loaded.root.status.value == "SUCCESS"


def test_a_repeated_name_fails_naming_both_sources(plugins, write_tree):
    reg = plugins(("first", "fake_bt_plugin"), ("second", "fake_bt_twin"))
    message = next(e for e in reg.errors if "registered twice" in e)
    assert "fake_bt_plugin:Says" in message and "fake_bt_twin:Says" in message
    assert "'first'" in message and "'second'" in message
    with pytest.raises(SourceFileError) as err:
        load_tree(write_tree("tree: t\nroot: {fake_says: {}}\n"), registry=reg)
    text = str(err.value)
    assert "node type 'fake_says' is unavailable" in text and "fake_bt_twin" in text


def test_add_raises_on_a_second_source():
    reg = Registry()
    reg.add(Entry("node", "x", object, source="a:X"))
    reg.add(Entry("node", "x", object, source="a:X"))  # the same declaration again is fine
    with pytest.raises(DuplicateEntryError, match="by a:X .* and by b:X"):
        reg.add(Entry("node", "x", object, source="b:X"))


def test_manifest_plugins_are_imported_only_when_named(plugins, write_tree):
    reg = plugins(("lazy", "lazy_bt_plugin:PLUGIN"))
    assert "fake_heavy" in reg.names("node")
    assert "lazy_bt_heavy" not in sys.modules
    load_tree(write_tree("tree: t\nroot: {sequence: [success]}\n"), registry=reg)
    assert "lazy_bt_heavy" not in sys.modules
    load_tree(write_tree("tree: t\nroot: {fake_heavy: {}}\n"), registry=reg)
    assert "lazy_bt_heavy" in sys.modules
    assert reg.get("node", "fake_heavy").plugin == "lazy"


def test_a_plugin_that_fails_to_import_is_reported_where_a_tree_names_it(plugins, write_tree):
    reg = plugins(("lazy", "lazy_bt_plugin:PLUGIN"))
    with pytest.raises(SourceFileError) as err:
        load_tree(write_tree("tree: t\nroot:\n  sequence: [fake_missing, fake_promised]\n"),
                  registry=reg)
    text = str(err.value)
    assert "tree.yaml:3:14: node type 'fake_missing' is unavailable: plugin 'lazy' failed " \
           "to import lazy_bt_missing: ModuleNotFoundError" in text
    assert "lists node type 'fake_promised' in module lazy_bt_liar, but importing it did " \
           "not register it" in text


def test_unknown_names_mention_broken_plugins(plugins, write_tree):
    reg = plugins(("broken", "broken_bt_plugin"))
    with pytest.raises(SourceFileError) as err:
        load_tree(write_tree("tree: t\nroot: {fake_says: {}}\n"), registry=reg)
    assert "unknown node type 'fake_says'" in str(err.value)
    assert "plugin 'broken' failed to load: RuntimeError: plugin bug" in str(err.value)


def test_project_manifests_match_what_their_modules_register():
    reg = registry.default_registry()
    for kind in registry.KINDS:
        claimed = set(reg.names(kind))
        loaded = reg.entries(kind)
        assert set(loaded) == claimed, kind
    assert not reg.errors
    for module, kinds in _project_manifests().items():
        declared = {(e.kind, e.name) for e in registry._DECLARED.get(module, [])}
        listed = {(kind, name) for kind, names in kinds.items() for name in names}
        assert declared == listed, module


def _project_manifests() -> dict:
    out: dict = {}
    for package in ("bt_clutter.tasks", "bt_clutter.sim", "bt_clutter.perception",
                    "bt_clutter.primitives"):
        out.update(importlib.import_module(package).PLUGIN)
    return out


def test_entries_describe_themselves():
    reg = registry.default_registry()
    entry = reg.get("node", "primitive")
    assert entry is not None and entry.plugin == "core"
    assert entry.params["slot"].required
    assert entry.writes == ("last_outcome", "last_failure", "failed_targets")
    assert entry.summary.startswith("Plan and execute")
    assert reg.get("world", "clock") is not None
    assert reg.get("primitive", "testing.scripted") is not None


def test_import_target_errors_are_messages():
    with pytest.raises(ImportError, match="expected 'package.module:Name'"):
        registry.import_target("no_colon_here")
