"""Node manifests declare every blackboard key a node writes.

Every node type of ``bt_clutter/nodes/builtins.py`` is built from a small corpus
of parameter values (each required parameter, and every optional ``namespace``,
gets one), ticked, and the keys that appeared on the blackboard are compared
with what the loader was told the tree writes: a key written but not declared is
one a later node could not read ("nothing writes it").
"""

from __future__ import annotations

import textwrap
from typing import Any

import py_trees
import pytest
import yaml

from bt_clutter.guards import guard_tree
from bt_clutter.loader import load_tree
from bt_clutter.registry import default_registry

# One value per parameter name: enough to build every builtin node.
VALUES: dict[str, Any] = {
    "key": "/k",
    "key1": "/a",
    "key2": "/b",
    "items": "/items",
    "as": "/item",
    "value": 1,
    "checks": [{"key": "/a", "operator": "==", "value": 1}, {"key": "/b", "operator": ">", "value": 0}],
    "conditions": [{"key": "/a", "value": 1}, {"key": "/b", "value": 1}],
    "queue": ["running", "success"],
    "condition": "success",
    "namespace": "results",
    "selected": None,
}
WRITES = ("INITIALISED", "WRITE", "UNSET")
SEEDED = {"/a": 1, "/b": 2, "/k": "success", "/items": [1, 2]}


def builtin_nodes() -> dict[str, Any]:
    return {name: e for name, e in default_registry().entries("node").items()
            if e.module == "bt_clutter.nodes.builtins"}


def body(name: str, entry: Any) -> dict[str, Any]:
    params = {k: VALUES[k] for k, p in entry.params.items()
              if (p.required or k == "namespace") and VALUES.get(k) is not None}
    if entry.arity == "decorator":
        params["child"] = {"tick_counter": {"name": "Wash Up", "duration": 1}}
    elif entry.arity == "composite":
        params["children"] = [{"tick_counter": {"name": "Wash Up", "duration": 1}},
                              {"tick_counter": {"name": "Dry", "duration": 1}}]
    return {name: params}


@pytest.mark.parametrize("name", sorted(builtin_nodes()))
def test_every_key_a_builtin_writes_is_declared(write_tree, name):
    entry = builtin_nodes()[name]
    text = yaml.safe_dump({"tree": "t", "blackboard": SEEDED, "root": body(name, entry)},
                          sort_keys=False)
    py_trees.blackboard.Blackboard.clear()
    loaded = load_tree(write_tree(text))
    loaded.seed_blackboard()
    guard_tree(loaded.root, lambda node, exc, where: str(exc))  # a node that raises fails
    py_trees.blackboard.Blackboard.enable_activity_stream()
    try:
        for _ in range(4):
            loaded.root.tick_once()
        stream = py_trees.blackboard.Blackboard.activity_stream
        assert stream is not None
        written = {item.key for item in stream.data if item.activity_type in WRITES}
    finally:
        py_trees.blackboard.Blackboard.disable_activity_stream()
    declared = {k for info in loaded.info.values() for k in info.writes}
    assert written <= declared, f"{name} writes {sorted(written - declared)} undeclared"


def test_a_tree_can_read_what_check_blackboard_variable_values_writes(write_tree):
    path = write_tree(textwrap.dedent("""
        tree: t
        blackboard: {/a: 1, /b: 2}
        root:
          sequence:
            - check_blackboard_variable_values:
                namespace: results
                logic: or
                checks: [{key: /a, value: 1}, {key: /b, value: 1}]
            - check_blackboard_variable_value: {key: results/2, value: false}
    """))
    loaded = load_tree(path)
    loaded.seed_blackboard()
    loaded.root.tick_once()
    assert loaded.root.status == py_trees.common.Status.SUCCESS


def test_the_manifest_lists_the_namespace_writes():
    from bt_clutter.programs.cli import node_records

    records = {r["name"]: r for r in node_records(["node"])}
    assert records["check_blackboard_variable_values"]["writes"] == ["$namespace/#checks"]
    assert records["either_or"]["writes"] == ["$namespace/#conditions"]
    assert records["pick_up_where_you_left_off"]["writes"] == ["/{child}_done"]
