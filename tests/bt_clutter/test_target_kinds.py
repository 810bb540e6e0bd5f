"""Target kinds: what each primitive declares, how `nodes` lists it, what the loader checks."""

from __future__ import annotations

import json
from typing import Any

import pytest

from bt_clutter.loader import load_tree
from bt_clutter.primitive import TARGET_KINDS, accepted_targets, reference_kind
from bt_clutter.programs.cli import main
from bt_clutter.registry import default_registry
from bt_clutter.yamlsrc import SourceFileError


def problems_of(path: Any) -> list[tuple[int, int, str]]:
    with pytest.raises(SourceFileError) as exc:
        load_tree(path)
    return [(p.line, p.col, p.message) for p in exc.value.problems]


def test_references_have_a_kind_and_other_mappings_none():
    assert reference_kind({"object": "target"}) == "target"
    assert reference_kind({"object": 3}) == "object"
    assert reference_kind({"object": True}) is None
    assert reference_kind({"object": 1, "kind": "pick"}) is None
    assert reference_kind("move") is None
    assert reference_kind({"region": 2}) == "region"
    assert reference_kind({"region": "2"}) is None
    assert reference_kind({"cell": [0, 1]}) == "cell"
    assert reference_kind({"cell": [0, True]}) is None and reference_kind({"cell": [1]}) is None


def test_every_manipulation_primitive_declares_known_target_kinds():
    entries = default_registry().entries("primitive")
    undeclared = [name for name, e in entries.items()
                  if not accepted_targets(e.target) and not name.startswith("testing.")
                  and "deprecated" not in (e.doc or "")]
    assert undeclared == []
    for name, e in entries.items():
        assert set(accepted_targets(e.target)) <= set(TARGET_KINDS), name
    tabletop = accepted_targets(entries["tabletop.pick_drop"].target)
    assert {"grasp", "object", "region"} <= set(tabletop)
    assert accepted_targets(entries["contextual_grid.remove"].target) == ("action", "cell")


def test_the_tabletop_primitives_resolve_references_to_bricks_and_regions():
    from synthetic import make_belief, make_brick

    from bt_clutter.primitive import FailureReason, PrimitiveFailure
    from bt_clutter.primitives._common import resolve_brick, resolve_region

    belief = make_belief([make_brick(4, "2x2", 0.50, 0.0), make_brick(7, "2x4", 0.60, 0.05)])
    assert resolve_brick(belief, {"object": 7}).id == 7
    assert resolve_region(belief, {"object": 7}, ()).id == 0  # the brick's region
    assert resolve_region(belief, {"region": 0}, ()).id == 0
    assert resolve_brick(belief, {"region": 0}).id in (4, 7)  # its most isolated brick
    for bad, says in (({"object": 9}, "no brick 9"), ({"region": 3}, "no region 3"),
                      ({"object": "target"}, "the tabletop has no search target")):
        with pytest.raises(PrimitiveFailure) as err:
            resolve_brick(belief, bad)
        assert err.value.reason == FailureReason.NO_TARGET and says in str(err.value)


def test_a_grid_cell_reference_is_a_cell():
    from bt_clutter.primitives._search import parse_cell

    assert parse_cell({"cell": [1, 2]}) == (1, 2) == parse_cell([1, 2])


def test_the_shelf_primitives_declare_known_target_kinds():
    entries = default_registry().entries("primitive")
    declared = {name: accepted_targets(entries[name].target) for name in
                ("shelf_search.relocate", "shelf_search.push", "shelf_search.remove",
                 "shelf_search.replace")}
    assert declared["shelf_search.remove"] == ("move", "object", "target")
    assert declared["shelf_search.relocate"] == ("move",)
    assert all(set(kinds) <= set(TARGET_KINDS) for kinds in declared.values())


def test_nodes_lists_the_targets_in_text_and_json(capsys):
    assert main(["nodes", "--kind", "primitive"]) == 0
    text = capsys.readouterr().out
    block = text.split("\nshelf_search.remove — ")[1].split("\nshelf_search.")[0]
    assert "    targets: move, object, target" in block
    assert main(["nodes", "--kind", "primitive", "--json"]) == 0
    records = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert records["shelf_search.remove"]["targets"] == ["move", "object", "target"]
    assert records["shelf_search.push"]["targets"] == ["move"]


def test_a_reference_of_a_kind_the_primitive_does_not_take_is_refused_at_it(write_tree):
    path = write_tree("""
        tree: t
        world: {type: shelf}
        primitives: {relocate: shelf_search.relocate, remove: shelf_search.remove}
        root:
          sequence:
            - primitive: {slot: remove, target: {object: target}}
            - primitive: {slot: relocate, target: {object: target}}
            - primitive: {slot: remove, target: {thing: 2}}
    """)
    assert problems_of(path) == [
        (7, 43, "primitive slot 'relocate' takes targets move; {object: target} is a target"),
        (8, 41, "a target reference is {object: target} (the search target), {object: ID} "
                "(a perceived object or brick), {region: ID} or {cell: [ROW, COL]}, got "
                "{'thing': 2}")]



def test_fetch_loads_with_its_target_reference():
    loaded = load_tree("fetch")
    assert set(loaded.bindings) == {"relocate", "push", "remove", "replace"}


def test_a_reference_reaches_the_primitive_as_written():
    from bt_clutter import testing

    result = testing.run("""
tree: t
world: clock
primitives: {remove: testing.scripted}
root:
  primitive: {slot: remove, target: {object: target}}
""")
    assert result.status == "success"
    assert [c.target for c in result.calls] == [{"object": "target"}]
