"""contextual_search.yaml against Algorithm 2 written out as a loop; slots; recording."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.perception.contextual import contextual_perception
from bt_clutter.planners.contextual import decide_adaptive
from bt_clutter.primitive import PrimitiveFailure, plan_primitive
from bt_clutter.primitives.categorize import CategorizeOracle
from bt_clutter.primitives.grid_hand import GridRemove, GridReplace
from bt_clutter.primitives.grid_relocate import GridRelocate
from bt_clutter.runner import run_tree
from bt_clutter.shipped import tree_path
from bt_clutter.sim.contextual_grid import ContextualGridWorld, sample_spec

TREE = tree_path("contextual_search")
MODEL = default_context()


def direct_loop(world: ContextualGridWorld, planner: str, rng: np.random.Generator,
                max_steps: int = 300) -> str:
    """Algorithm 2 without a tree (the oracle): observe, decide, act; the stop reason."""
    prims: dict[str, Any] = {"categorize": CategorizeOracle(), "relocate": GridRelocate(),
                             "remove": GridRemove(), "replace": GridReplace()}
    belief = contextual_perception(world.observe(), None)
    for _ in range(max_steps):
        if belief.contextual.target_visible:
            return "target found"
        d = decide_adaptive(belief.contextual, planner, rng=rng)
        if d.action is None:
            return "no valid moves"
        prim = prims[d.action.kind]
        try:
            plan = plan_primitive(prim, belief, d.action.target(belief.contextual.state))
            gen = prim.execute(world.robot, plan)
            while True:
                next(gen)
        except StopIteration as done:
            if d.action.kind == "categorize":
                belief = belief.with_categories(done.value["categories"])
        except PrimitiveFailure:
            pass
        belief = contextual_perception(world.observe(), belief)
    return "step limit"


def tree_history(spec: Any, planner: str, seed: int, **kw: Any) -> tuple[dict, list]:
    worlds: list[ContextualGridWorld] = []
    summary = run_tree(TREE, scene=spec, seed=seed, params={"planner": planner},
                       on_tick=lambda tick, loaded: worlds.append(loaded.ctx.run.world)
                       if not worlds else None, **kw)
    return summary, worlds[0].history


@pytest.mark.slow
@pytest.mark.parametrize("planner,index", [("contextual-sc", 0), ("contextual-sc", 1),
                                           ("contextual-mc", 2), ("move-only", 3),
                                           ("random", 4)])
def test_tree_takes_the_same_actions_as_the_direct_loop(planner: str, index: int) -> None:
    spec = sample_spec(MODEL, 4, 5, objects=15, depth=1 + index % 3, seed=100 + index)
    # The loop draws every decision from one generator: the tree's planner nodes do
    # too with their streams pinned to one shared default_rng(seed) (bt_clutter.seeds).
    summary, history = tree_history(spec, planner, seed=index, pins={"nodes": "seed"})
    world = ContextualGridWorld(spec, MODEL)
    why = direct_loop(world, planner, np.random.default_rng(index))
    assert summary["status"] == "success" and why == "target found"
    assert history == world.history
    m = summary["metrics"]
    assert m["target_found"] and m["moves"] == world.moves
    if planner.startswith("contextual"):
        assert history[0][0] == "photograph"  # the first action is a categorization
        assert m["categorize_actions"] >= 1 and m["decisions"] >= 1 and m["lbp_solves"] > 0
    else:
        assert m["categorize_actions"] == 0 and "photograph" not in {h[0] for h in history}


def test_cloud_categorizer_waits_on_the_sim_clock() -> None:
    spec = sample_spec(MODEL, 4, 5, objects=15, depth=2, seed=7)
    summary, history = tree_history(spec, "contextual-mc", seed=0,
                                    primitives={"categorize": "categorize.cloud"})
    m = summary["metrics"]
    assert summary["status"] == "success"
    assert m["categorize_latency_s"] > 60 and m["categorize_cost"] > 0
    assert summary["sim_time_s"] >= m["categorize_latency_s"]
    assert m["service_seconds"] == pytest.approx(m["categorize_latency_s"])
    assert m["categorized_objects"] == sum(h[0] == "photograph" for h in history)


def test_wrong_prior_is_a_parameter() -> None:
    spec = sample_spec(MODEL, 4, 5, objects=14, depth=1, seed=8)
    summary = run_tree(TREE, scene=spec, seed=0, params={"context": "swapped"})
    assert summary["status"] == "success"


def test_recording_shows_fig_4_5(tmp_path) -> None:
    from rerun.chunk import RrdReader

    rrd = tmp_path / "search.rrd"
    spec = sample_spec(MODEL, 4, 5, objects=15, depth=2, seed=9)
    run_tree(TREE, scene=spec, seed=0, record=rrd)
    paths = set()
    for chunk in RrdReader(str(rrd)).stream().to_chunks():
        paths.add(str(chunk.entity_path))
    for entity in ("/world/belief/grid", "/world/belief/p_y", "/metrics/gains/entropy_y",
                   "/world/plan/text", "/world/plan/action", "/world/truth"):
        assert entity in paths, entity


def test_bad_context_file_is_reported_when_the_tree_loads(tmp_path, capsys) -> None:
    from bt_clutter.programs.cli import main

    bad = tmp_path / "ctx.yaml"
    bad.write_text("categories: [Bowls, Plates]\ngroups: [[Bowls, Plate]]\n")
    assert main(["run", "contextual_search", "--quiet", "--param", f"context={bad}"]) == 2
    err = capsys.readouterr()
    text = err.out + err.err
    assert "contextual_search.yaml:" in text and "parameter 'context'" in text
    assert f"{bad}:2:18: unknown category 'Plate' (did you mean 'Plates'?)" in text
    assert "Traceback" not in text


def test_pomcp_runs_in_the_tree_and_repeats_from_its_seed() -> None:
    """planner: pomcp through contextual_search.yaml (the gain branch): it finds the
    target, and the same seed gives the same search."""
    spec = sample_spec(MODEL, 3, 3, objects=5, depth=1, seed=4)
    kw = {"params": {"planner": "pomcp", "pomcp_simulations": 30, "pomcp_particles": 24}}
    a = run_tree(TREE, scene=spec, seed=2, **kw)
    b = run_tree(TREE, scene=spec, seed=2, **kw)
    assert a["status"] == "success" and a["metrics"]["target_found"]
    assert a["metrics"]["moves"] == b["metrics"]["moves"]
    assert a["metrics"]["branch_gain"] == a["metrics"]["decisions"] >= 1
    assert a["metrics"]["categorize_actions"] == b["metrics"]["categorize_actions"]
