"""Benchmark: cost of the executive over plain py_trees (issue 2's speed targets).

* tick cost of a 61-node tree loaded from YAML vs the identical tree built by
  hand with py_trees, in the same process, interleaved rounds, median ratio
  (target <= 1.05); also the loaded tree with the runner's exception guards;
* load + validate of a 500-node tree file, median of warm runs (target <= 100 ms).

    bt-clutter bench executive [--ticks 2000] [--rounds 15]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import py_trees
import yaml

from bt_clutter.context import Context
from bt_clutter.loader import load_tree
from bt_clutter.registry import default_registry
from bt_clutter.runner import _guard


def tree_spec(groups: int) -> dict[str, Any]:
    """A sequence of `groups` selectors, each [failure, success]: 1 + 3*groups nodes."""
    return {"sequence": {"memory": False, "children": [
        {"selector": {"memory": False, "children": ["failure", "success"]}}
        for _ in range(groups)]}}


def hand_built(groups: int) -> py_trees.behaviour.Behaviour:
    return py_trees.composites.Sequence("sequence", memory=False, children=[
        py_trees.composites.Selector("selector", memory=False, children=[
            py_trees.behaviours.Failure(name="failure"), py_trees.behaviours.Success(name="success")])
        for _ in range(groups)])


def write_tree(directory: Path, name: str, spec: dict[str, Any]) -> Path:
    path = directory / name
    path.write_text(yaml.safe_dump({"tree": name, "root": spec}, sort_keys=False))
    return path


def time_ticks(root: py_trees.behaviour.Behaviour, ticks: int) -> float:
    start = time.perf_counter()
    for _ in range(ticks):
        root.tick_once()
    return time.perf_counter() - start


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ticks", type=int, default=2000, help="ticks per timing round")
    parser.add_argument("--rounds", type=int, default=15, help="interleaved timing rounds")


def main(args: argparse.Namespace) -> int:
    default_registry().entries("node")
    with tempfile.TemporaryDirectory() as tmp:
        small = write_tree(Path(tmp), "t61.yaml", tree_spec(20))
        big = write_tree(Path(tmp), "t500.yaml", {"sequence": {"memory": False, "children": [
            *tree_spec(166)["sequence"]["children"], "success"]}})
        loaded = load_tree(small)
        guarded = load_tree(small)
        for node in guarded.root.iterate():  # as the runner does: every node guarded
            _guard(node, Context())
        hand = hand_built(20)
        assert loaded.node_count == 61 == sum(1 for _ in hand.iterate())
        ratios, guarded_ratios = [], []
        for _ in range(args.rounds):
            t_hand = time_ticks(hand, args.ticks)
            t_loaded = time_ticks(loaded.root, args.ticks)
            t_guarded = time_ticks(guarded.root, args.ticks)
            ratios.append(t_loaded / t_hand)
            guarded_ratios.append(t_guarded / t_hand)
        hand_us = time_ticks(hand, args.ticks) / args.ticks * 1e6
        cold_start = time.perf_counter()
        big_loaded = load_tree(big)
        cold = (time.perf_counter() - cold_start) * 1000
        loads = []
        for _ in range(7):
            start = time.perf_counter()
            load_tree(big)
            loads.append((time.perf_counter() - start) * 1000)
    print(f"61-node tree: hand-built py_trees {hand_us:.1f} us/tick")
    print(f"tick cost ratio, loaded / hand-built:            {statistics.median(ratios):.3f} "
          f"(median of {args.rounds} rounds x {args.ticks} ticks; target <= 1.05)")
    print(f"tick cost ratio, loaded + guards on all nodes / hand-built: "
          f"{statistics.median(guarded_ratios):.3f}")
    print(f"load + validate {big_loaded.node_count}-node tree: {statistics.median(loads):.1f} ms "
          f"median of 7 (first load {cold:.1f} ms; target <= 100 ms)")
    return 0
