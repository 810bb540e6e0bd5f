"""A decision's solves batched, shared by renamed categories and pruned: the same decisions.

The baseline is the solver as it was: every evidence set solved alone in the
log domain, no sharing (``Solver(batch=False, symmetry=False)``). On first
views of sampled 4x5 worlds, and after a first categorization (the gain
branch, which weighs moves), every contextual planner must choose the same
action, with the same alternatives and gains equal to 1e-6, in fewer LBP
solves, when the batched solves run in the log domain (``linear=False``).
Pruning moves that cannot win keeps the action and its gain exactly. The
linear-domain kernel (the default) is held to the same fixed points in
``tests/cooccurrence/test_lbp_linear.py``; its decisions can differ where the
evidence is mirror-symmetric (docs/benchmarks.md), so they are not compared
here."""

from __future__ import annotations

import pytest

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.cooccurrence.mrf import grid_mrf
from bt_clutter.cooccurrence.solver import Solver
from bt_clutter.perception.contextual import contextual_perception
from bt_clutter.planners.contextual import CONTEXTUAL, Decision, GainModel, decide
from bt_clutter.sim.contextual_grid import ContextualGridWorld, sample_spec

MODEL = default_context()
MRF = grid_mrf(MODEL, 4, 5)


def first_views(n: int) -> list[tuple[ContextualGridWorld, object]]:
    out = []
    for k in range(n):
        spec = sample_spec(MODEL, 4, 5, objects=(14, 16), depth=1 + k % 3, seed=500 + k)
        world = ContextualGridWorld(spec, MODEL)
        out.append((world, contextual_perception(world.observe(), None).contextual.state))
    return out


def both(state: object, planner: str) -> tuple[Decision, Decision]:
    def solver() -> Solver:
        return Solver(MRF, linear=False)

    new = decide(ContextualBelief.create(state, MODEL, solver=solver()), planner,  # type: ignore[arg-type]
                 prune=False)
    pruned = decide(ContextualBelief.create(state, MODEL, solver=solver()), planner)  # type: ignore[arg-type]
    old = decide(ContextualBelief.create(state, MODEL, solver=Solver(MRF, batch=False,  # type: ignore[arg-type]
                                                                      symmetry=False)), planner,
                 prune=False)
    # pruning: the same plan and gain, bit for bit, in no more solves
    assert [(a.kind, a.cells) for a in pruned.actions] == [(a.kind, a.cells) for a in new.actions]
    assert pruned.gain == new.gain and pruned.solves <= new.solves
    return new, old


def same(new: Decision, old: Decision) -> None:
    assert [(a.kind, a.cells) for a in new.actions] == [(a.kind, a.cells) for a in old.actions]
    assert [(a.kind, a.cells) for a in new.alternatives] == \
        [(a.kind, a.cells) for a in old.alternatives]
    # permuted marginals equal a direct solve's to rounding, which LBP's stopping test
    # (a message change below 1e-4) can carry to ~1e-7 in a gain
    assert new.gain == pytest.approx(old.gain, abs=1e-6)
    assert new.branch == old.branch and new.fallbacks == old.fallbacks


def test_first_and_second_decisions_are_unchanged() -> None:
    for world, state in first_views(2):
        for planner in CONTEXTUAL:
            new, old = both(state, planner)
            same(new, old)
            assert new.solves < old.solves  # one solve per class of exchangeable categories
        # after the first categorization: moves weighed against each other (and, for the
        # per-action reading, against one more categorization)
        cell = new.actions[0].cells[0]
        label = state.occupants[cell]  # type: ignore[attr-defined]
        name = world.spec.objects[state.cell(cell)].category  # type: ignore[attr-defined]
        after = state.with_category(label, MODEL.state_of(name))  # type: ignore[attr-defined]
        for planner in ("contextual-sc", "contextual-sc-per-action"):
            new, old = both(after, planner)
            same(new, old)
            assert new.solves <= old.solves


def test_prefetched_gains_equal_gains_computed_one_by_one() -> None:
    _, state = first_views(1)[0]
    cells = state.uncategorized_visible()  # type: ignore[attr-defined]
    orders = [state.reveal_order(c) for c in state.visible_objects()]  # type: ignore[attr-defined]
    orders = [o for o in orders if o]
    b = ContextualBelief.create(state, MODEL, solver=Solver(MRF, linear=False))  # type: ignore[arg-type]
    together = GainModel(b)
    together.prefetch(cells, orders)
    for c in cells:
        alone = GainModel(ContextualBelief.create(state, MODEL, solver=Solver(  # type: ignore[arg-type]
            MRF, batch=False, symmetry=False)))
        assert together.categorize_gain(c) == pytest.approx(alone.categorize_gain(c), abs=1e-6)
    for o in orders:
        alone = GainModel(ContextualBelief.create(state, MODEL, solver=Solver(  # type: ignore[arg-type]
            MRF, batch=False, symmetry=False)))
        got, ref = together.reveal_outcomes(o), alone.reveal_outcomes(o)
        assert [name for name, _, _ in got] == [name for name, _, _ in ref]
        for (_, p, h), (_, p_ref, h_ref) in zip(got, ref, strict=True):
            assert (p, h) == pytest.approx((p_ref, h_ref), abs=1e-6)


def test_pruning_skips_solves_on_a_crowded_grid_and_keeps_the_decision() -> None:
    """On 6x8 (45 objects), after a first categorization: the decision that weighs moves
    is the unpruned one, in fewer solves; pruned moves are left out of the alternatives."""
    model_mrf = grid_mrf(MODEL, 6, 8)
    spec = sample_spec(MODEL, 6, 8, objects=(41, 46), depth=2, seed=3)
    world = ContextualGridWorld(spec, MODEL)
    state = contextual_perception(world.observe(), None).contextual.state
    cell = state.uncategorized_visible()[0]
    state = state.with_category(state.occupants[cell],
                                MODEL.state_of(spec.objects[state.cell(cell)].category))
    runs = {}
    for prune in (False, True):
        b = ContextualBelief.create(state, MODEL, solver=Solver(model_mrf))
        runs[prune] = decide(b, "contextual-sc", prune=prune)
    full, pruned = runs[False], runs[True]
    assert full.branch == pruned.branch == "gain"
    assert [(a.kind, a.cells) for a in pruned.actions] == [(a.kind, a.cells) for a in full.actions]
    assert pruned.gain == full.gain
    assert pruned.solves < 0.8 * full.solves
    weighed = {(a.kind, a.cells): a.gain for a in full.alternatives}
    for a in pruned.alternatives:  # every alternative listed was weighed to the end
        if (a.kind, a.cells) in weighed:
            assert a.gain == weighed[(a.kind, a.cells)]
