"""The fast check that a context's prior can produce the requested world (issue 25)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from bt_clutter.cooccurrence.context_file import default_context, loads_context
from bt_clutter.cooccurrence.feasibility import infeasible, pilot_counts
from bt_clutter.programs.cli import main
from bt_clutter.sim.contextual_grid import sample_spec

# Objects repel each other: a 4x5 grid holds 2-11 of them, never 15.
SPARSE = "context: sparse\ncategories: [A, B]\nlevels: {high: 0.5, medium: 0.5, low: 0.5}\n"


def test_the_default_prior_reaches_the_thesis_worlds() -> None:
    counts = pilot_counts(default_context(), 4, 5)
    assert counts.low <= 15 <= counts.high  # the pilot sees the requested count itself
    for objects in (14, 15, 16, (14, 16)):
        assert infeasible(default_context(), 4, 5, objects, 2) is None


def test_a_sparse_prior_is_refused_with_what_it_produces() -> None:
    model = loads_context(SPARSE)
    counts = pilot_counts(model, 4, 5)
    assert counts.high + counts.margin < 15  # far out of reach, not a near miss
    why = infeasible(model, 4, 5, 15, 2)
    assert why is not None and why.startswith(
        f"context 'sparse' puts {counts.low}-{counts.high} objects (mean")
    assert "raise the object levels ('levels')" in why
    # what it does produce is accepted
    assert infeasible(model, 4, 5, round(counts.mean), 1) is None


def test_the_sampler_refuses_at_once_instead_of_after_every_chain() -> None:
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="out of its reach"):
        sample_spec(loads_context(SPARSE), 4, 5, objects=15, depth=2, seed=0)
    assert time.perf_counter() - t0 < 5.0  # the 50 chains took ~27 s of CPU before


@pytest.mark.parametrize("objects, depth, says", [
    (15, 4, "a target at depth 4 needs more than 4 rows"),
    (2, 2, "a target at depth 2 needs at least 3 objects"),
])
def test_counts_that_cannot_hold_a_target_at_its_depth(objects, depth, says) -> None:
    assert infeasible(default_context(), 4, 5, objects, depth) == says


def test_run_refuses_a_world_its_context_cannot_produce_at_load(capsys, tmp_path: Path) -> None:
    ctx = tmp_path / "sparse.yaml"
    ctx.write_text(SPARSE)
    t0 = time.perf_counter()
    code = main(["run", "contextual_search", "--world-param", f"context={ctx}",
                 "--param", f"context={ctx}"])
    err = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - t0 < 10.0
    assert f"world 'contextual_grid': context '{ctx}' puts" in err and "15 objects are out" in err


def test_a_prior_that_does_not_know_the_worlds_categories_is_refused_at_load(capsys,
                                                                           tmp_path: Path) -> None:
    ctx = tmp_path / "flat.yaml"
    ctx.write_text("context: flat\ncategories: [A, B]\nlevels: {high: 1, medium: 1, low: 1}\n"
                   "free: {free: 1, object: 1}\n")
    code = main(["validate", "contextual_search", "--world-param", f"context={ctx}"])
    err = capsys.readouterr().err
    assert code == 2
    assert "perception pipeline 'contextual': the prior 'default' (Mugs & Glasses" in err
    assert "does not know the categories 'A', 'B' of the world's context" in err
