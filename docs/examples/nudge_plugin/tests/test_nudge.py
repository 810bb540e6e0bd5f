"""The plan on its own (no world), then the tree on the clock world."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_clutter.primitive import PrimitiveFailure
from bt_clutter.runner import run_tree
from nudge_plugin.nudge import Nudge, NudgeParams

TREE = Path(__file__).resolve().parents[1] / "trees" / "nudge.yaml"


def test_plan_splits_the_push_into_ticks() -> None:
    plan = Nudge().plan(None, "box 3", NudgeParams(distance=0.05, step=0.01))
    assert (plan.target, plan.distance, plan.ticks) == ("box 3", 0.05, 5)


def test_plan_refuses_what_it_cannot_do() -> None:
    with pytest.raises(PrimitiveFailure) as failure:
        Nudge().plan(None, None, NudgeParams())
    assert failure.value.reason == "no_target"
    with pytest.raises(PrimitiveFailure) as failure:
        Nudge().plan(None, "box 3", NudgeParams(distance=1.0))
    assert failure.value.reason == "unreachable"


def test_the_tree_runs_both_nudges() -> None:
    summary = run_tree(TREE)
    assert summary["status"] == "success"
    assert summary["bindings"]["nudge"] == "nudge_plugin.nudge"
    assert summary["primitives"]["nudge"]["executions"] == 2
