"""Includes: shipped trees by name, the included tree's world, and wiring errors that
point at the include line of the including file with the ``remap:`` that fixes them."""

from __future__ import annotations

import re

import pytest

from bt_clutter.loader import load_tree
from bt_clutter.shipped import shipped_tree_names, tree_path, trees_dir
from bt_clutter.yamlsrc import SourceFileError

# A tree with no world whose root is the subtree ``sub.yaml`` beside it.
INCLUDES_SUB = """
    tree: t
    root:
      include: {file: sub.yaml}
"""


def problems(path, **kwargs) -> list[str]:
    with pytest.raises(SourceFileError) as info:
        load_tree(path, **kwargs)
    return [str(p) for p in info.value.problems]


def only(path, **kwargs) -> str:
    found = problems(path, **kwargs)
    assert len(found) == 1, found
    return found[0]


# ------------------------------------------------------------- include: {tree: NAME}


def test_a_shipped_tree_is_included_by_name_from_any_directory(write_tree, tmp_path,
                                                               monkeypatch):
    monkeypatch.chdir(tmp_path)  # nowhere near trees/
    (tmp_path / "deep").mkdir()
    path = write_tree("""
        tree: fetchish
        world: {type: shelf, objects: 4}
        root:
          sequence:
            children:
              - include: {tree: shelf_search, scope: search}
              - success
    """, name="deep/fetchish.yaml")
    loaded = load_tree(path)
    alone = load_tree("shelf_search")
    assert loaded.node_count == alone.node_count + 2
    # the shipped tree's own keys live in the include's scope, its include of the
    # horizon subtree (file: subtrees/horizon.yaml) resolved next to the shipped file
    assert loaded.blackboard["/search/plan_ready"] is False
    assert loaded.blackboard["/search/horizon"] == 1
    horizon = [i for i in loaded.info.values() if i.type == "increment" and "horizon" in
               str(i.writes)]
    assert horizon and horizon[0].writes == ["/search/horizon"]
    assert horizon[0].file == str(trees_dir() / "subtrees" / "horizon.yaml")
    assert loaded.bindings["push"] == "shelf_search.push"  # its primitives fill free slots


def test_a_shipped_subtree_is_included_by_name(write_tree):
    path = write_tree("""
        tree: t
        blackboard: {plan_ready: false, horizon: 1}
        root:
          include: {tree: horizon, params: {max_horizon: 3},
                    remap: {plan_ready: plan_ready, horizon: horizon}}
    """)
    loaded = load_tree(path)
    names = [n.name for n in loaded.root.iterate()]
    assert loaded.root.name == "plan ready or a longer horizon"
    assert "increase horizon" in names and loaded.node_count == 3
    assert "horizon" in shipped_tree_names()
    assert tree_path("horizon") == trees_dir() / "subtrees" / "horizon.yaml"  # run NAME too


def test_a_misspelt_name_gets_did_you_mean_and_the_shipped_names(write_tree):
    path = write_tree("""
        tree: t
        root:
          include: {tree: shelf_serch}
    """)
    message = only(path)
    assert message.startswith(f"{path}:3:19: include: no shipped tree named 'shelf_serch' "
                              "(did you mean 'shelf_search'?); shipped: ")
    assert message.endswith(", ".join(shipped_tree_names()))
    assert "horizon" in message and "sort" in message


@pytest.mark.parametrize("body, col, says", [
    ("{tree: sort, file: sort.yaml}", 25, "exactly one of 'tree'"),
    ("{scope: x}", 12, "exactly one of 'tree'"),
    ("{tree: trees/sort.yaml}", 19, "not a path: use 'file: trees/sort.yaml'"),
    ("{tree: 3}", 19, "must be a shipped tree's name, got number 3"),
])
def test_exactly_one_of_tree_and_file(write_tree, body, col, says):
    path = write_tree(f"""
        tree: t
        root:
          include: {body}
    """)
    message = only(path)
    assert message.startswith(f"{path}:3:{col}: ") and says in message, message


def test_file_stays_relative_to_the_including_file(write_tree, tmp_path, monkeypatch):
    (tmp_path / "parts").mkdir()
    write_tree("""
        tree: sub
        root: success
    """, name="parts/sub.yaml")
    path = write_tree(INCLUDES_SUB, name="parts/main.yaml")
    monkeypatch.chdir(tmp_path)
    assert load_tree(path).node_count == 1


# ------------------------------------------------------------- the included tree's world


def test_an_included_tree_of_another_world_is_one_problem_at_the_include(write_tree):
    path = write_tree("""
        tree: t
        world: tabletop
        root:
          sequence:
            - success
            - include: {tree: shelf_search}
    """)
    shipped = trees_dir() / "shelf_search.yaml"
    assert only(path) == (
        f"{path}:6:7: included tree 'shelf_search' is written for world 'shelf' "
        f"({shipped}:23:8), not for the including tree's world 'tabletop': include a tree "
        "written for world 'tabletop' or for no world")


def test_an_included_world_needs_the_including_tree_to_name_it(write_tree):
    path = write_tree("""
        tree: t
        root:
          include: {tree: shelf_search}
    """)
    assert only(path).endswith("but the including tree names no world: add "
                               "'world: {type: shelf}' to it")


def test_the_including_trees_world_parameters_are_the_runs(write_tree):
    write_tree("""
        tree: sub
        world: {type: grid, rows: 5}
        root: success
    """, name="sub.yaml")
    path = write_tree("""
        tree: t
        world: {type: grid, cols: 3}
        root:
          include: {file: sub.yaml}
    """)
    loaded = load_tree(path)
    assert loaded.world_type == "grid" and loaded.world_params == {"cols": 3}
    bare = write_tree("""
        tree: t
        world: grid
        root:
          include: {file: sub.yaml}
    """, name="bare.yaml")
    assert load_tree(bare).world_params == {}  # the subtree's dt sets nothing


def test_an_included_trees_world_parameters_are_still_checked(write_tree):
    sub = write_tree("""
        tree: sub
        world: {type: grid, rowz: 5}
        root: success
    """, name="sub.yaml")
    path = write_tree("""
        tree: t
        world: grid
        root:
          include: {file: sub.yaml}
    """)
    assert only(path).startswith(f"{sub}:2:21: world 'grid' has no parameter 'rowz' "
                                 "(did you mean 'rows'?)")


def test_included_primitives_fill_only_the_slots_the_includer_leaves_free(
        write_tree, monkeypatch, tmp_path):
    write_tree("""
        from bt_clutter.testing import ScriptedPrimitive as Mine
    """, name="include_doubles.py")
    monkeypatch.syspath_prepend(str(tmp_path))
    write_tree("""
        tree: sub
        world: clock
        primitives: {work: testing.scripted, other: testing.scripted}
        root:
          sequence:
            - primitive: {slot: work}
            - primitive: {slot: other}
    """, name="sub.yaml")
    path = write_tree("""
        tree: t
        world: clock
        primitives: {work: "include_doubles:Mine"}
        root:
          include: {file: sub.yaml}
    """)
    assert load_tree(path).bindings == {"work": "include_doubles:Mine", "other": "testing.scripted"}


# ------------------------------------------------------------- wiring errors and remap


def test_a_subtree_key_the_includer_writes_elsewhere_names_the_remap(write_tree):
    write_tree("""
        tree: picker
        root:
          sequence:
            - condition: {key: belief}
            - set: {key: picked, value: true}
    """, name="picker.yaml")
    path = write_tree("""
        tree: t
        root:
          sequence:
            - set: {key: belief, value: 1}
            - include: {file: picker.yaml}
    """)
    message = only(path)
    assert message.startswith(
        f"{path}:5:7: included tree 'picker.yaml' (scope /picker/): node 'condition' at "), message
    assert message.endswith("reads /picker/belief but nothing writes it; fix it on this "
                            "include with remap: {belief: /belief}")


def test_a_nested_include_wired_to_absolute_keys_names_the_remap_that_fixes_it(write_tree):
    """The shipped search tree's horizon include once remapped to /plan_ready: fine at
    the root, broken once included under a scope; the error is the includer's."""
    write_tree("""
        tree: inner
        inputs: [ready]
        root: {condition: {key: ready}}
    """, name="inner.yaml")
    write_tree("""
        tree: search
        blackboard: {plan_ready: false}
        root:
          sequence:
            - set: {key: plan_ready, value: true}
            - include: {file: inner.yaml, remap: {ready: /plan_ready}}
    """, name="search.yaml")
    path = write_tree("""
        tree: t
        root:
          sequence:
            - success
            - include: {file: search.yaml, scope: search}
    """)
    message = only(path)
    assert message.startswith(f"{path}:5:7: included tree 'search.yaml' (scope /search/): "
                              "its include of inner.yaml ("), message
    assert message.endswith("takes input 'ready' as /plan_ready but nothing writes it; fix "
                            "it on this include with remap: {plan_ready: /plan_ready}")
    fix = re.search(r"remap: (\{.*\})$", message).group(1)
    fixed = path.read_text().replace("scope: search}", f"scope: search, remap: {fix}}}")
    path.write_text(fixed)
    assert load_tree(path).node_count == 5  # the remap the message names fixes it


def test_a_key_nothing_near_is_the_generic_advice_at_the_include(write_tree):
    write_tree("""
        tree: sub
        root: {condition: {key: goal}}
    """, name="sub.yaml")
    path = write_tree("""
        tree: t
        blackboard: {target: 1}
        root:
          include: {file: sub.yaml}
    """)
    assert only(path) == (
        f"{path}:4:3: included tree 'sub.yaml' (scope /sub/): node 'condition' at "
        f"{path.parent / 'sub.yaml'}:2:8 reads /sub/goal but nothing writes it; write "
        "/sub/goal in the including tree, remap it on this include to a key that is written "
        "(remap: {goal: /key}; written: /target) or list it under 'inputs:'")


def test_errors_of_the_root_file_itself_keep_their_own_position(write_tree):
    path = write_tree("""
        tree: t
        root: {condition: {key: nowhere}}
    """)
    assert only(path).startswith(f"{path}:2:8: node 'condition' reads blackboard key "
                                 "'/nowhere' but nothing writes it")


def test_a_slot_a_subtree_runs_and_nothing_binds_is_the_includers_to_bind(write_tree,
                                                                             clock_tree):
    write_tree("""
        tree: sub
        root: {primitive: {slot: spread}}
    """, name="sub.yaml")
    path = clock_tree("""
        sequence:
          - primitive: {slot: work}
          - include: {file: sub.yaml}
    """)
    assert only(path) == (
        f"{path}:7:7: included tree 'sub.yaml': its node at {path.parent / 'sub.yaml'}:2:26 "
        "runs primitive slot 'spread', which nothing binds; bind it in this tree's "
        "'primitives:' (spread: IMPLEMENTATION) or with --primitive spread=IMPLEMENTATION "
        "(bound slots: work)")
    assert load_tree(path, primitives={"spread": "testing.scripted"}).node_count == 3


def test_with_world_an_includer_without_a_world_takes_the_rebound_one(write_tree):
    write_tree("""
        tree: sub
        world: grid
        root: success
    """, name="sub.yaml")
    path = write_tree(INCLUDES_SUB)
    assert "the including tree names no world" in only(path)
    assert load_tree(path, world="grid").world_type == "grid"
    assert "not for the including tree's world 'clock'" in only(path, world="clock")


def test_a_shipped_name_given_as_file_says_to_use_tree(write_tree):
    path = write_tree("""
        tree: t
        root:
          include: {file: shelf_search}
    """)
    assert only(path) == (f"{path}:3:19: included file not found: {path.parent / 'shelf_search'}"
                          "; the shipped tree 'shelf_search' is included with "
                          "'tree: shelf_search'")
