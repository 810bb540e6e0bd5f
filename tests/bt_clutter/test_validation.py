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


# One bad tree, one problem: (tree, how the message is matched, the message); a message
# that starts with ":" follows the file's path.
ONE_PROBLEM = [
    pytest.param("""
        tree: t
        root:
          sequence:
            - succes
    """, "==",
                 ":4:7: unknown node type 'succes' (did you mean 'success'?)",
                 id="unknown node type suggests closest"),
    pytest.param("""
        tree: t
        root:
          retry: {attemps: 2, child: success}
    """, "startswith",
                 ":3:11: node 'retry' has no parameter 'attemps' (did you mean 'attempts'?)",
                 id="unknown parameter suggests closest"),
    pytest.param("""
        tree: t
        root:
          for_each: {as: item, child: success}
    """, "startswith",
                 ":3:3: node 'for_each' needs parameter 'items'",
                 id="missing required parameter"),
    pytest.param("""
        tree: t
        root:
          tick_counter: {duration: soon}
    """, "==",
                 ":3:28: node 'tick_counter': parameter 'duration' expected an integer, got "
                 'string "soon"',
                 id="mistyped parameter"),
    pytest.param("""
        tree: t
        root:
          parallel: {policy: all_of_them, children: [success]}
    """, "in",
                 "parameter 'policy' expected one of 'success_on_all'",
                 id="choice parameter"),
    pytest.param("""
        tree: t
        root:
          selector: []
    """, "==",
                 ":3:13: node 'selector' needs at least one child (a non-empty 'children' list)",
                 id="composite without children"),
    pytest.param("""
        tree: t
        root:
          success: {}
          failure: {}
    """, "in",
                 "a node is a mapping with exactly one key",
                 id="node mapping with two types"),
    pytest.param("""
        tree: t
        primitives: {spread: testing.scripted}
        root:
          primitive: {slot: spred}
    """, "==",
                 ":4:21: primitive slot 'spred' is not bound (did you mean 'spread'?); bind it "
                 "under 'primitives:' (bound slots: spread)",
                 id="unbound slot"),
    pytest.param("""
        tree: t
        primitives: {spread: testing.scripted}
        root:
          primitive: {slot: spread, stepz: 3}
    """, "in",
                 "primitive slot 'spread' has no parameter 'stepz' (did you mean 'steps'?)",
                 id="primitive params checked against the bound class"),
    pytest.param("""
        tree: t
        root:
          sequence:
            - set: {key: count, value: 1}
            - condition: {key: cuont, op: ">", value: 0}
    """, "==",
                 ":5:7: node 'condition' reads blackboard key '/cuont' but nothing writes it "
                 "(did you mean '/count'?); declare it under 'inputs:' if it comes from outside",
                 id="blackboard read nothing writes"),
    pytest.param("""
        tree: t
        params: {n: 2}
        root:
          retry: {attempts: $m, child: success}
    """, "in",
                 "unknown parameter '$m'",
                 id="unknown tree parameter reference"),
    pytest.param("""
        tree: t
        world: {type: clok}
        root: success
    """, "in",
                 "unknown world type 'clok' (did you mean 'clock'?)",
                 id="unknown world and world param"),
    pytest.param("""
        tree: t
        root:
          observe: {pipeline: nothing_like_it}
    """, "in",
                 "unknown perception pipeline 'nothing_like_it'",
                 id="unknown perception pipeline"),
    pytest.param("""
        tree: t
        root:
          parallel:
            policy: success_on_selected
            selected: [fetch, wach]
            children: [{success: {name: fetch}}, {running: {name: watch}}]
    """, "==",
                 ":5:23: node 'parallel': parameter 'selected': no child named 'wach' (did you "
                 "mean 'watch'?); children: fetch, watch",
                 id="parallel selected names are checked with a suggestion"),
    pytest.param("""
        tree: t
        root:
          parallel:
            policy: success_on_selected
            children: [success, running]
    """, "startswith",
                 ":3:3: node 'parallel': parameter 'selected': policy success_on_selected needs "
                 "'selected'",
                 id="parallel success on selected needs selected"),
]


@pytest.mark.parametrize("tree,how,message", ONE_PROBLEM)
def test_one_problem_with_its_position(write_tree, tree: str, how: str, message: str) -> None:
    path = write_tree(tree)
    found = only(path)
    expected = f"{path}{message}" if message.startswith(":") else message
    matched = {"==": found == expected, "startswith": found.startswith(expected),
               "in": expected in found}
    assert matched[how], found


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


def test_unknown_top_level_key_and_missing_root(write_tree):
    path = write_tree("""
        tree: t
        primitive: {}
    """)
    found = problems(path)
    assert found[0] == (f"{path}:1:1: missing 'root': the tree's root node")
    assert found[1].startswith(f"{path}:2:1: unknown top-level key 'primitive' "
                               "(did you mean 'primitives'?)")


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


# ---------------------------------------------------------------- issue 8


def test_whole_node_errors_point_at_the_node_key_in_block_style(write_tree):
    path = write_tree("""
        tree: t
        root:
          sequence:
            - timeout:
                child: success
            - parallel:
                policy: success_on_one
            - retry:
                attempts: 2
                children: [success]
    """)
    found = problems(path)
    assert found == [
        f"{path}:4:7: node 'timeout' needs parameter 'seconds' (a number: simulated seconds "
        "before FAILURE)",
        f"{path}:6:7: node 'parallel' needs at least one child (a non-empty 'children' list)",
        f"{path}:10:9: node 'retry' is a decorator: it takes exactly one 'child', not 'children'",
    ]


def test_name_is_substituted_from_params(write_tree):
    path = write_tree("""
        tree: t
        params: {label: first step}
        root:
          sequence:
            - success: {name: $label}
    """)
    loaded = load_tree(path)
    assert [n.name for n in loaded.root.iterate()] == ["first step", "sequence"]
    assert load_tree(path, params={"label": "other"}).root.children[0].name == "other"


def test_included_subtree_inputs_are_provided_by_the_including_tree(write_tree):
    write_tree("""
        tree: sub
        inputs: [target]
        root: {condition: {key: target}}
    """, name="sub.yaml")
    ok = write_tree("""
        tree: main
        blackboard: {goal: 1}
        root:
          include: {file: sub.yaml, remap: {target: goal}}
    """, name="ok.yaml")
    assert load_tree(ok).node_count == 1
    missing = write_tree("""
        tree: main
        root:
          include: {file: sub.yaml}
    """, name="missing.yaml")
    assert only(missing) == (
        f"{missing}:3:3: sub.yaml takes input 'target' (/sub/target) but nothing in the "
        "including tree writes it; write it, remap it to a key that is written "
        "(remap: {target: /key}) or list it under 'inputs:'")


def test_a_rejected_node_keeps_its_writes(write_tree):
    path = write_tree("""
        tree: t
        blackboard: {items: [1, 2]}
        root:
          sequence:
            - set: {key: plan, value: 1, valu: 2}
            - for_each: {items: items, as: item, child: {condition: {key: item}}, max: 3}
            - condition: {key: plan}
    """)
    found = problems(path)
    assert len(found) == 2, found  # no "'/plan' ... nothing writes it", no "'/item' ..."
    assert all("has no parameter" in p for p in found)


def test_scene_and_grid_files_are_recognised(write_tree):
    scene = write_tree("bricks:\n  - {size: 2x2, color: red, x: 0.5, y: 0.0}\n", name="s.yaml")
    grid = write_tree("rows: 3\ncols: 3\nobjects: [[0, 0]]\n", name="g.yaml")
    assert only(scene).startswith(f"{scene}:1:1: this is a tabletop scene file, not a tree file")
    assert only(grid).startswith(f"{grid}:1:1: this is a grid file, not a tree file")


def test_world_params_are_validated_at_load_time(write_tree):
    path = write_tree("""
        tree: t
        world: {type: grid, rows: 40}
        root: success
    """)
    assert only(path) == f"{path}:2:27: world 'grid': parameter 'rows' must be at most 16, got 40"
    crowded = write_tree("""
        tree: t
        world: {type: grid, rows: 3, cols: 3, objects: 20}
        root: success
    """, name="crowded.yaml")
    assert only(crowded) == (f"{crowded}:2:15: world 'grid': cannot place 20 objects in a 3x3 "
                             "grid (at most 9)")
    with pytest.raises(SourceFileError) as info:
        load_tree(crowded, world_params={"objects": 4, "rws": 2})
    assert [str(p) for p in info.value.problems] == [
        "<command line>:1:1: --world-param rws: world 'grid' has no parameter 'rws' (did you "
        "mean 'rows'?); its parameters: rows, cols, objects, target"]
    assert load_tree(crowded, world_params={"objects": 4}).world_params["objects"] == 4


def test_unknown_overrides_are_errors_with_suggestions(write_tree):
    path = write_tree("""
        tree: t
        primitives: {spread: testing.scripted}
        params: {horizon: 2}
        root: {primitive: {slot: spread}}
    """)
    with pytest.raises(SourceFileError) as info:
        load_tree(path, params={"horizn": 3}, primitives={"spred": "testing.scripted",
                                                     "": "panda.spread"})
    assert [str(p) for p in info.value.problems] == [
        "<command line>:1:1: --param horizn: tree.yaml has no parameter 'horizn' (did you mean "
        "'horizon'?); it takes horizon",
        "<command line>:1:1: --primitive =panda.spread: expected SLOT=IMPLEMENTATION "
        "(e.g. spread=panda.spread)",
        "<command line>:1:1: --primitive spred=...: the tree has no primitive slot 'spred' "
        "(did you mean 'spread'?); its slots: spread",
    ]


def test_params_are_typed_by_their_default_or_declared_type(write_tree):
    path = write_tree("""
        tree: t
        params:
          h0: 2
          gain: {default: 0.5, type: float, doc: a weight}
          label: {type: str}
        blackboard: {horizon: $h0, gain: $gain, label: $label}
        root: success
    """)
    with pytest.raises(SourceFileError) as info:
        load_tree(path, params={"h0": "abc", "gain": "high"})
    assert [str(p) for p in info.value.problems] == [
        "<command line>:1:1: --param gain: tree.yaml: parameter 'gain' expected a number, got "
        "string \"high\" (declared a number by its default 0.5)",
        "<command line>:1:1: --param h0: tree.yaml: parameter 'h0' expected an integer, got "
        "string \"abc\" (declared an integer by its default 2)",
    ]
    with pytest.raises(SourceFileError):
        load_tree(path, params={"h0": 2.5})
    loaded = load_tree(path, params={"h0": 3, "gain": 1, "label": 7})
    assert loaded.blackboard == {"/horizon": 3, "/gain": 1, "/label": "7"}
