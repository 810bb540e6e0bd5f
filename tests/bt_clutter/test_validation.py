"""Every validation rule: a bad file, the exact position and the message."""

from __future__ import annotations

import pytest

from bt_clutter.loader import load_tree
from bt_clutter.yamlsrc import SourceFileError


def problems(path) -> list[str]:
    with pytest.raises(SourceFileError) as info:
        load_tree(path)
    return [str(p) for p in info.value.problems]


def only(path) -> str:
    found = problems(path)
    assert len(found) == 1, found
    return found[0]


def test_unknown_node_type_suggests_closest(write_tree):
    path = write_tree("""
        tree: t
        root:
          sequence:
            - succes
    """)
    assert only(path) == f"{path}:4:7: unknown node type 'succes' (did you mean 'success'?)"


def test_unknown_parameter_suggests_closest(write_tree):
    path = write_tree("""
        tree: t
        root:
          retry: {attemps: 2, child: success}
    """)
    assert only(path).startswith(f"{path}:3:11: node 'retry' has no parameter 'attemps' "
                                 "(did you mean 'attempts'?)")


def test_missing_required_parameter(write_tree):
    path = write_tree("""
        tree: t
        root:
          for_each: {as: item, child: success}
    """)
    msg = only(path)
    assert msg.startswith(f"{path}:3:3: node 'for_each' needs parameter 'items'")


def test_mistyped_parameter(write_tree):
    path = write_tree("""
        tree: t
        root:
          tick_counter: {duration: soon}
    """)
    assert only(path) == (f"{path}:3:28: node 'tick_counter': parameter 'duration' "
                          'expected an integer, got string "soon"')


def test_choice_parameter(write_tree):
    path = write_tree("""
        tree: t
        root:
          parallel: {policy: all_of_them, children: [success]}
    """)
    assert "parameter 'policy' expected one of 'success_on_all'" in only(path)


def test_composite_without_children(write_tree):
    path = write_tree("""
        tree: t
        root:
          selector: []
    """)
    assert only(path) == (f"{path}:3:13: node 'selector' needs at least one child "
                          "(a non-empty 'children' list)")


def test_decorator_needs_exactly_one_child(write_tree):
    path = write_tree("""
        tree: t
        root:
          sequence:
            - inverter: {}
            - inverter: {child: [success, failure]}
            - inverter: {children: [success]}
    """)
    found = problems(path)
    assert f"{path}:4:7: node 'inverter' is a decorator: it needs exactly one 'child'" in found
    assert (f"{path}:5:25: node 'inverter' is a decorator: 'child' must be one node, "
            "not a list") in found
    assert any(p.startswith(f"{path}:6:18: node 'inverter' is a decorator: it takes exactly "
                            "one 'child'") for p in found)


def test_node_mapping_with_two_types(write_tree):
    path = write_tree("""
        tree: t
        root:
          success: {}
          failure: {}
    """)
    assert "a node is a mapping with exactly one key" in only(path)


def test_unbound_slot(write_tree):
    path = write_tree("""
        tree: t
        primitives: {spread: testing.scripted}
        root:
          primitive: {slot: spred}
    """)
    assert only(path) == (f"{path}:4:21: primitive slot 'spred' is not bound (did you mean "
                          "'spread'?); bind it under 'primitives:' (bound slots: spread)")


def test_slot_bound_to_unimportable_or_non_primitive(write_tree):
    path = write_tree("""
        tree: t
        primitives:
          a: no_such_module:Thing
          b: bt_clutter.clock:SimClock
          c: testing.scriptd
        root: success
    """)
    found = problems(path)
    assert found[0].startswith(f"{path}:3:6: cannot import primitive 'no_such_module:Thing'")
    assert found[1] == (f"{path}:4:6: 'bt_clutter.clock:SimClock' is not a primitive: "
                        "expected a class with plan() and execute()")
    assert found[2].startswith(f"{path}:5:6: unknown primitive 'testing.scriptd' "
                               "(did you mean 'testing.scripted'?)")


def test_primitive_params_checked_against_the_bound_class(write_tree):
    path = write_tree("""
        tree: t
        primitives: {spread: testing.scripted}
        root:
          primitive: {slot: spread, stepz: 3}
    """)
    assert "primitive slot 'spread' has no parameter 'stepz' (did you mean 'steps'?)" in only(path)


def test_blackboard_read_nothing_writes(write_tree):
    path = write_tree("""
        tree: t
        root:
          sequence:
            - set: {key: count, value: 1}
            - condition: {key: cuont, op: ">", value: 0}
    """)
    assert only(path) == (f"{path}:5:7: node 'condition' reads blackboard key '/cuont' but "
                          "nothing writes it (did you mean '/count'?); declare it under "
                          "'inputs:' if it comes from outside")


def test_declared_inputs_and_initial_blackboard_are_fine(write_tree):
    path = write_tree("""
        tree: t
        inputs: [given]
        blackboard: {start: 1}
        root:
          sequence:
            - condition: {key: given}
            - condition: {key: start}
    """)
    assert load_tree(path).node_count == 3


def test_include_cycle(write_tree):
    write_tree("""
        tree: b
        root:
          include: {file: a.yaml}
    """, name="b.yaml")
    path = write_tree("""
        tree: a
        root:
          include: {file: b.yaml}
    """, name="a.yaml")
    found = problems(path)
    assert any("include cycle: a.yaml -> b.yaml -> a.yaml" in p for p in found), found


def test_include_unknown_param_and_missing_file(write_tree):
    write_tree("""
        tree: sub
        params: {mode: x}
        root: success
    """, name="sub.yaml")
    path = write_tree("""
        tree: main
        root:
          sequence:
            - include: {file: sub.yaml, params: {mdoe: y}}
            - include: {file: nowhere.yaml}
    """)
    found = problems(path)
    assert any("sub.yaml has no parameter 'mdoe' (did you mean 'mode'?)" in p for p in found)
    assert any(p.startswith(f"{path}:5:23: included file not found") for p in found)


def test_unknown_tree_parameter_reference(write_tree):
    path = write_tree("""
        tree: t
        params: {n: 2}
        root:
          retry: {attempts: $m, child: success}
    """)
    assert "unknown parameter '$m'" in only(path)


def test_unknown_top_level_key_and_missing_root(write_tree):
    path = write_tree("""
        tree: t
        primitive: {}
    """)
    found = problems(path)
    assert found[0] == (f"{path}:1:1: missing 'root': the tree's root node")
    assert found[1].startswith(f"{path}:2:1: unknown top-level key 'primitive' "
                               "(did you mean 'primitives'?)")


def test_unknown_world_and_world_param(write_tree):
    path = write_tree("""
        tree: t
        world: {type: clok}
        root: success
    """)
    assert "unknown world type 'clok' (did you mean 'clock'?)" in only(path)


def test_all_problems_of_a_file_at_once(write_tree):
    path = write_tree("""
        tree: t
        root:
          sequence:
            - succes
            - retry: {attempts: x, child: success}
            - nope: {}
    """)
    assert len(problems(path)) == 3


def test_unknown_perception_pipeline(write_tree):
    path = write_tree("""
        tree: t
        root:
          observe: {pipeline: nothing_like_it}
    """)
    assert "unknown perception pipeline 'nothing_like_it'" in only(path)
