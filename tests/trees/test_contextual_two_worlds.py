"""Issue 13: one search tree, two worlds.

``trees/contextual_search.yaml`` loads unchanged on the contextual grid and,
rebound with ``--world shelf``, on the pybullet shelf: the same node structure,
the shelf's slot bindings; on a hand-built placement both runs find the target
and contextual-MC needs fewer moves than move-only on each world.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.loader import load_tree
from bt_clutter.runner import run_tree
from bt_clutter.sim.contextual_grid import ContextualGridSpec
from bt_clutter.yamlsrc import SourceFileError

TREE = "contextual_search"
SHELF_SLOTS = {"categorize": "shelf_contextual.categorize", "relocate": "shelf_contextual.relocate",
               "remove": "shelf_contextual.remove", "replace": "shelf_contextual.replace",
               "push": "shelf_contextual.push"}


def structure(loaded):
    """Every node's type and unique path, in tree order."""
    return [(loaded.info[id(n)].type if id(n) in loaded.info else type(n).__name__,
             loaded.paths[id(n)]) for n in loaded.root.iterate()]


def test_the_loader_reports_the_same_nodes_on_both_worlds() -> None:
    grid = load_tree(TREE)
    shelf = load_tree(TREE, world="shelf")
    assert grid.world_type == "contextual_grid" and shelf.world_type == "shelf"
    assert structure(grid) == structure(shelf)
    assert len(structure(grid)) == grid.node_count == shelf.node_count
    assert grid.bindings["relocate"] == "grid.relocate"
    assert shelf.bindings == SHELF_SLOTS
    # the tree's grid parameters are dropped; the shelf starts from its rebind parameters
    assert shelf.world_params == {"context": "default", "objects": 5}


def test_command_line_bindings_win_over_the_worlds_defaults() -> None:
    shelf = load_tree(TREE, world="shelf", primitives={"categorize": "categorize.oracle"},
                      world_params={"objects": 4})
    assert shelf.bindings["categorize"] == "categorize.oracle"
    assert shelf.bindings["relocate"] == "shelf_contextual.relocate"
    assert shelf.world_params["objects"] == 4


def test_rebinding_errors_name_the_problem() -> None:
    with pytest.raises(SourceFileError) as exc:
        load_tree(TREE, world="shelff")
    (p,) = exc.value.problems
    assert (p.file, p.line, p.col) == ("<command line>", 1, 1)
    assert "unknown world type 'shelff'" in p.message and "did you mean 'shelf'" in p.message
    # a tree whose slots the shelf has no default for: one problem per slot, at its binding;
    # and each observe whose pipeline does not read the shelf's camera, at the pipeline
    with pytest.raises(SourceFileError) as exc:
        load_tree("sort", world="shelf")
    slots = [p.message for p in exc.value.problems if "has no default binding" in p.message]
    assert len(slots) == 4 and all("--primitive" in m for m in slots)
    pipelines = [p.message for p in exc.value.problems if "perception pipeline" in p.message]
    assert len(pipelines) == 2 and all("'tabletop' only" in m for m in pipelines)
    assert len(exc.value.problems) == 6
    assert all(p.file.endswith("sort.yaml") and p.line > 1 for p in exc.value.problems)
    with pytest.raises(SourceFileError) as exc:
        load_tree(TREE, world="shelf", world_params={"columns": 2, "objects": 9})
    assert any("objects" in p.message for p in exc.value.problems)


@pytest.mark.slow
def test_validate_checks_the_rebinding_from_the_command_line() -> None:
    ok = subprocess.run([sys.executable, "-m", "bt_clutter", "validate", "trees/contextual_search.yaml",
                         "--world", "shelf"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert "shelf_contextual.categorize" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "bt_clutter", "validate",
                          "trees/contextual_search.yaml", "--world", "shelff"],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert "did you mean 'shelf'" in bad.stderr and "Traceback" not in bad.stderr


# A 2 x 4 placement (back row first): the target (a Breakfast Drink) stands behind the
# Breakfast Food of column 3; Mugs & Glasses and Bowls elsewhere. Categorizing the front
# row points a contextual planner at column 3 at once; move-only opens columns at random.
LAYOUT = ["1 1 2 5", "1 2 1 4"]
TARGET = (1, 3)
SEED = 1  # move-only's tie-breaks open column 3 late with this seed


def moves(summary) -> int:
    return sum(summary["primitives"][s]["executions"] for s in ("relocate", "remove", "replace"))


@pytest.mark.sim
@pytest.mark.parametrize("world", [None, "shelf"])
def test_both_worlds_find_the_target_and_context_saves_moves(world) -> None:
    spec = ContextualGridSpec.from_layout(default_context(), LAYOUT, TARGET)
    runs = {p: run_tree(TREE, scene=spec, world_type=world, seed=SEED, params={"planner": p})
            for p in ("move-only", "contextual-mc")}
    for p, s in runs.items():
        assert s["status"] == "success", (p, s["reason"])
        assert s["metrics"]["target_found"], p  # ground truth: the target is in view
    assert s["world"] == (world or "contextual_grid")
    assert runs["contextual-mc"]["metrics"]["categorized_objects"] == 4
    assert moves(runs["contextual-mc"]) == 1
    assert moves(runs["contextual-mc"]) < moves(runs["move-only"])


@pytest.mark.sim
def test_the_cloud_categorizer_stays_available_behind_the_slot_on_the_shelf() -> None:
    spec = ContextualGridSpec.from_layout(default_context(), LAYOUT, TARGET)
    s = run_tree(TREE, scene=spec, world_type="shelf", seed=SEED,
                 params={"planner": "contextual-mc"},
                 primitives={"categorize": "categorize.cloud"})
    assert s["status"] == "success" and s["bindings"]["categorize"] == "categorize.cloud"
    m = s["metrics"]
    assert m["photographs"] == 4 and m["categorize_cost"] > 0
    assert m["service_seconds"] == pytest.approx(m["categorize_latency_s"])
    assert s["sim_time_s"] > m["service_seconds"]  # the crowd's minutes count on the clock


@pytest.mark.sim
@pytest.mark.slow
def test_a_refused_move_is_not_planned_again_on_the_three_row_shelf() -> None:
    """Issue 24: with three rows and the target at depth 2, seed 8 planned the same
    relocation 299 times, each refused for a collision, until "no progress after 300
    iterations". Every failure now enters the refusal memory once, and the search finds
    the target with other moves (on the experiments' camera). Placements now keep grasp
    paths free, so seed 8 is refused nothing; this scene of the 4 x 3 experiment (8
    objects) starts with an object whose grasp its diagonal neighbours block."""
    seen: dict = {}
    s = run_tree(TREE, world_type="shelf", seed=20305916,
                 world_params={"rows": 3, "objects": 8, "target_depth": 2,
                               "depth_noise": "kinect"},
                 on_tick=lambda tick, loaded: seen.setdefault("run", loaded.ctx.run))
    failed = [(c.slot, str(c.target)) for c in seen["run"].calls
              if c.outcome == "failure" and c.slot in ("relocate", "remove", "replace")]
    assert s["status"] == "success", s["reason"]
    assert s["metrics"]["target_found"]
    assert 0 < len(failed) == len(set(failed)) <= 6  # no move refused twice
    assert s["metrics"].get("refused_moves", 0) <= len(failed) and s["metrics"]["decisions"] <= 12
