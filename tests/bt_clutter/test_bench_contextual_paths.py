"""``bench contextual --same-decisions``: whole searches both ways, every decision timed
(no timing asserted)."""

from __future__ import annotations

import pytest

from bt_clutter.benchmarks import contextual_paths


def test_sign_test() -> None:
    assert contextual_paths._sign_test(5, 5) == 1.0
    assert contextual_paths._sign_test(0, 6) == pytest.approx(2 / 64)


@pytest.mark.slow
def test_one_search_both_ways_is_the_same_and_every_decision_is_timed(capsys) -> None:
    """The exact variant (batched solves in the log domain, pruned moves) against the old
    path on the thesis study's first world."""
    contextual_paths.bench_same_decisions(1, kernel="log", planners=("contextual-sc",))
    out = capsys.readouterr().out
    assert "1/1 identical in found, moves, decisions, categorized_objects; 1/1 in lbp_" in out
    assert "new path, " in out and "old path, " in out and "old / new CPU time" in out
    # the tree's plan_branch is restored
    import bt_clutter.tasks.contextual as task
    from bt_clutter.planners.contextual import plan_branch

    assert task.plan_branch is plan_branch
