"""Benchmark: the cost of the executive over plain py_trees.

* tick cost of a 61-node tree loaded from YAML, and of the same tree with the
  runner's exception guards on every node (:func:`bt_clutter.guards.guard_tree`),
  against the identical tree built by hand with py_trees (target: <= 1.05 with
  guards); also, for information, with the event observer hooked in as the
  runner does;
* load + validate of a 500-node tree file, median of warm runs (target <= 100 ms).

The trees are timed in interleaved rounds, the order rotating every round, so
a slow moment of a shared machine hits every variant alike; each round is timed
in CPU time of this process (``time.process_time``), so time other processes take
from it does not count; the ratio is the median of the per-round ratios (the
ratio of the fastest rounds is printed too).

    bt-clutter bench executive [--ticks 500] [--rounds 41]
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

from bt_clutter.context import RunState
from bt_clutter.guards import guard_tree
from bt_clutter.loader import load_tree
from bt_clutter.registry import default_registry
from bt_clutter.tree_observer import TreeObserver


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
    """CPU seconds of this process for ``ticks`` ticks."""
    start = time.process_time()
    for _ in range(ticks):
        root.tick_once()
    return time.process_time() - start


def time_observed(root: py_trees.behaviour.Behaviour, observer: TreeObserver, ticks: int) -> float:
    """Ticks as the runner does them: every yielded node to the observer, then its log."""
    start = time.process_time()
    for tick in range(ticks):
        for node in root.tick():
            observer.ticked(node)
        observer.after_tick(tick)
    observer.run.events.clear()  # keep memory flat between rounds
    observer.run.transitions.clear()
    observer.run._logged = 0
    return time.process_time() - start


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ticks", type=int, default=500, help="ticks per timing round")
    parser.add_argument("--rounds", type=int, default=41, help="interleaved timing rounds")


def main(args: argparse.Namespace) -> int:
    default_registry().entries("node")
    with tempfile.TemporaryDirectory() as tmp:
        small = write_tree(Path(tmp), "t61.yaml", tree_spec(20))
        big = write_tree(Path(tmp), "t500.yaml", {"sequence": {"memory": False, "children": [
            *tree_spec(166)["sequence"]["children"], "success"]}})
        loaded = load_tree(small)
        guarded = load_tree(small)
        guard_tree(guarded.root, lambda node, exc, where: str(exc))
        observed = load_tree(small, run=RunState())
        guard_tree(observed.root, lambda node, exc, where: str(exc))
        observer = TreeObserver(observed, observed.ctx.run)
        hand = hand_built(20)
        assert loaded.node_count == 61 == sum(1 for _ in hand.iterate())
        timers = {
            "hand": lambda: time_ticks(hand, args.ticks),
            "loaded": lambda: time_ticks(loaded.root, args.ticks),
            "guarded": lambda: time_ticks(guarded.root, args.ticks),
            "observed": lambda: time_observed(observed.root, observer, args.ticks),
        }
        names = list(timers)
        times: dict[str, list[float]] = {name: [] for name in names}
        for round_ in range(args.rounds):
            shift = round_ % len(names)
            for name in names[shift:] + names[:shift]:
                times[name].append(timers[name]())
        cold_start = time.process_time()
        big_loaded = load_tree(big)
        cold = (time.process_time() - cold_start) * 1000
        loads = []
        for _ in range(7):
            start = time.process_time()
            load_tree(big)
            loads.append((time.process_time() - start) * 1000)

    def ratio(name: str) -> tuple[float, float]:
        per_round = [t / h for t, h in zip(times[name], times["hand"], strict=True)]
        return statistics.median(per_round), min(times[name]) / min(times["hand"])

    hand_us = statistics.median(times["hand"]) / args.ticks * 1e6
    print(f"61-node tree: hand-built py_trees {hand_us:.1f} us/tick (median, CPU time)")
    print(f"{args.rounds} interleaved rounds x {args.ticks} ticks, order rotating, CPU time of "
          "this process; ratios are medians of per-round ratios (fastest rounds in brackets)")
    for name, label in (("loaded", "loaded from YAML"),
                        ("guarded", "loaded + guards on all nodes"),
                        ("observed", "loaded + guards + event observer (as `run`)")):
        median, fastest = ratio(name)
        target = "  target <= 1.05" if name == "guarded" else ""
        print(f"tick cost ratio, {label + ' / hand-built:':52s} {median:.3f}  [{fastest:.3f}]{target}")
    print(f"load + validate {big_loaded.node_count}-node tree: {statistics.median(loads):.1f} ms "
          f"CPU, median of 7 (first load {cold:.1f} ms; target <= 100 ms)")
    return 0
