"""The four planners on hand-built states where the right action is known."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.contextual import ContextualBelief
from bt_clutter.beliefs.search_state import CellStatus, SearchObject, SearchState
from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.planners.contextual import (
    decide,
    decide_adaptive,
    move_out,
    plans_at_horizon,
    reveal_plan,
    valid_moves,
)

MODEL = default_context()
CSTAR = MODEL.state_of("Breakfast Drinks")
FOOD = MODEL.state_of("Breakfast Food")
MUGS = MODEL.state_of("Mugs & Glasses")
RNG = np.random.default_rng


def front_row(rows: int = 3, cols: int = 5, free_cols: tuple[int, ...] = ()) -> SearchState:
    """Objects across the front row except ``free_cols`` (seen free to the back)."""
    s = SearchState.empty(rows, cols, target_category=CSTAR)
    free = [(r, c) for c in free_cols for r in range(rows)]
    objects = {(0, c): f"obj{c}" for c in range(cols) if c not in free_cols}
    return s.observed(free=free, objects=objects)


def belief(s: SearchState) -> ContextualBelief:
    return ContextualBelief.create(s, MODEL)


def test_move_only_opens_the_deepest_unknown_column() -> None:
    # column 0 hides 2 unknown cells, column 1 one (its object stands at row 1), column 2 is free
    s = SearchState.empty(3, 3, target_category=CSTAR).observed(
        free=[(0, 1), (0, 2), (1, 2), (2, 2)], objects={(0, 0): "a", (1, 1): "b"})
    d = decide(belief(s), "move-only", rng=RNG(0))
    assert d.action.kind == "relocate" and d.action.cells[0] == 0 and d.gain == 2.0
    assert d.action.cells[1] == 8  # deepest cell of the fully seen column: hides nothing


def test_contextual_first_action_is_a_categorization() -> None:
    b = belief(front_row(free_cols=(4,)))
    sc = decide(b, "contextual-sc")
    assert sc.branch == "first" and sc.action.kind == "categorize" and len(sc.action.cells) == 1
    assert sc.gain == max(a.gain for a in sc.alternatives)
    mc = decide(b, "contextual-mc")
    assert mc.action.kind == "categorize" and mc.action.cells == (0, 1, 2, 3)


def test_contextual_searches_next_to_related_categories() -> None:
    """Drinks' group mates on the left, unrelated mugs on the right: the best move opens
    a column on the left; with every front object categorized, no categorization left."""
    s = front_row(free_cols=(2,))
    for c, cat in ((0, FOOD), (1, FOOD), (3, MUGS), (4, MUGS)):
        s = s.with_category(f"obj{c}", cat)
    b = belief(s)
    d = decide(b, "contextual-sc", use_threshold=False)
    assert d.branch == "gain" and d.action.is_move
    assert d.action.cells[0] in (0, 1)
    p = b.p_y.reshape(3, 5)
    assert p[:, :2].sum() > p[:, 3:].sum()


def test_threshold_reveals_the_likeliest_cell() -> None:
    s = front_row(free_cols=(2,))
    for c, cat in ((0, CSTAR), (1, FOOD), (3, MUGS), (4, MUGS)):
        s = s.with_category(f"obj{c}", cat)
    b = belief(s)
    cell = int(np.argmax(b.p_y))
    d = decide(b, "contextual-sc", threshold=float(b.p_y.max()) - 1e-6)
    assert d.branch == "threshold"
    assert d.action.cells[0] == cell % 5  # the object in front of that cell
    assert decide(b, "contextual-sc", threshold=1.0).branch != "threshold"


def test_remove_when_nowhere_to_put_it() -> None:
    s = front_row(rows=2, cols=3)  # front row full: no visible free cell
    a = move_out(s, 0, None)
    assert a is not None and a.kind == "remove"
    held = s.removed(0).observed(free=[(0, 0)], objects={(1, 0): "x"}, held="obj0")
    # holding, and the only free cell is in the column the object must leave
    assert move_out(held, 3, None) is None
    # the other columns open by moving their object into (0, 0)
    plans = plans_at_horizon(held, 1, None)
    assert sorted(m[-1].cells for m, _ in plans) == [(1, 0), (2, 0)]
    assert all(m[-1].kind == "relocate" for m, _ in plans)


def placed_in_front() -> SearchState:
    """4x3. Objects 'x' and 'y' (first seen in the middle column) were put at (0,0)
    and (0,2), in front of the known objects 'deep0' (2,0) and 'deep2' (2,2), behind
    which (3,0) and (3,2) are unseen; 'front' stands at (1,1). The visible objects
    are categorized (mugs), so no categorization is left to do."""
    u, f, o = CellStatus.UNKNOWN, CellStatus.FREE, CellStatus.OCCUPIED
    status = np.array([o, f, o, f, o, f, o, f, o, u, f, u], dtype=np.int8)
    original = np.array([0, 0, 0, 0, 1, 0, 1, 1, 1, -1, 1, -1], dtype=np.int8)
    objects = {"x": SearchObject("x", 10, 0, MUGS), "y": SearchObject("y", 7, 2, MUGS),
               "front": SearchObject("front", 4, 4, MUGS), "deep0": SearchObject("deep0", 6, 6),
               "deep2": SearchObject("deep2", 8, 8)}
    return SearchState(4, 3, status, original, objects, None, "target", CSTAR)


def test_horizon_is_raised_when_placed_objects_hide_known_ones() -> None:
    s = placed_in_front()
    assert [s.reveal_order(i) for i in s.visible_objects()] == [[], [], []]
    b = belief(s)
    d1 = decide(b, "contextual-sc", horizon=1, use_threshold=False)
    assert d1.actions == () and not d1.exhausted
    d = decide_adaptive(b, "contextual-sc", use_threshold=False)
    assert d.horizon == 2 and len(d.actions) == 2 and d.gain > 0
    assert d.actions[0].cells[0] in (0, 2)  # clear 'x' or 'y' first ...
    assert d.actions[1].cells[0] in (6, 8)  # ... then move the object it hid


def test_fallback_when_no_positive_gain_at_max_horizon() -> None:
    b = belief(placed_in_front())
    d = decide_adaptive(b, "contextual-sc", use_threshold=False, max_horizon=1)
    assert d.branch == "fallback" and d.exhausted
    assert d.action is not None and d.action.cells[0] in (0, 2)


def test_reveal_plan_moves_every_object_in_front() -> None:
    s = placed_in_front()
    plan = reveal_plan(s, 9, None)  # (3, 0): behind 'x' and 'deep0'
    assert plan is not None and [a.cells[0] for a in plan] == [0, 6]
    assert reveal_plan(s, 4, None) is None  # a seen cell needs no revealing


def test_random_is_seeded_and_valid() -> None:
    s = front_row(free_cols=(4,))
    b = belief(s)
    a = [decide(b, "random", rng=RNG(5)).action for _ in range(3)]
    assert a[0] == a[1] == a[2]
    assert a[0] in valid_moves(s)
    kinds = {decide(b, "random", rng=RNG(k)).action.kind for k in range(40)}
    assert kinds <= {"relocate", "remove"} and "relocate" in kinds


def test_unknown_planner() -> None:
    with pytest.raises(ValueError, match="planner must be one of"):
        decide(belief(front_row()), "greedy")


def test_the_two_readings_of_sc() -> None:
    """contextual-sc categorizes once per search; contextual-sc-per-action weighs another
    categorization against the moves at every step; max_categorized turns one into the
    other."""
    s = front_row(free_cols=(4,)).with_category("obj0", FOOD)
    b = belief(s)
    per_action = decide(b, "contextual-sc-per-action", use_threshold=False)
    once = decide(b, "contextual-sc", use_threshold=False)
    capped = decide(b, "contextual-sc-per-action", use_threshold=False, max_categorized=1)
    assert any(a.kind == "categorize" for a in per_action.alternatives)
    assert once.action.is_move and all(a.is_move for a in once.alternatives)
    assert capped.actions == once.actions
    # the first action is the same forced categorization under both readings
    first = belief(front_row(free_cols=(4,)))
    assert decide(first, "contextual-sc").actions == \
        decide(first, "contextual-sc-per-action").actions


def test_a_categorization_cost_is_charged_against_its_gain() -> None:
    s = front_row(free_cols=(4,)).with_category("obj0", FOOD)
    b = belief(s)
    free = decide(b, "contextual-sc-per-action", use_threshold=False)
    cat = [a for a in free.alternatives if a.kind == "categorize"]
    assert cat
    charged = decide(b, "contextual-sc-per-action", use_threshold=False, categorize_cost=0.25)
    for a in charged.alternatives:
        if a.kind == "categorize":
            same = next(c for c in cat if c.cells == a.cells)
            assert a.gain == pytest.approx(same.gain - 0.25)
    costly = decide(b, "contextual-sc-per-action", use_threshold=False, categorize_cost=10.0)
    assert costly.action.is_move


def test_a_refused_move_is_not_proposed_again_for_that_object_there() -> None:
    """The refusal memory (issue 24): a move the robot refused is left out of every
    planner's candidates while the same object stands in the same place."""
    s = SearchState.empty(3, 3, target_category=CSTAR).observed(
        free=[(0, 1), (0, 2), (1, 2), (2, 2)], objects={(0, 0): "a", (1, 1): "b"})
    first = decide(belief(s), "move-only", rng=RNG(0)).action
    assert (first.kind, first.cells) == ("relocate", (0, 8))
    key = s.move_key("relocate", first.cells)
    assert key == ("relocate", "a", 0, 8)
    refused = frozenset({key})
    for planner in ("move-only", "random", "contextual-mc"):
        for seed in range(5):
            d = decide_adaptive(belief(s), planner, rng=RNG(seed), refused=refused)
            assert d.actions, planner
            assert all(s.move_key(a.kind, a.cells) != key for a in d.actions), planner
    again = decide(belief(s), "move-only", rng=RNG(0), refused=refused).action
    assert again.cells[0] == 0 and again.cells != (0, 8)  # still column 0, another way
    # the same cells hold another object after "a" is gone: that one may be tried
    other = s.relocated(0, 2).relocated(4, 0)
    assert other.object_at(0).label == "b"
    assert replace_refused(other, refused).allows("relocate", (0, 8))
    assert not replace_refused(s, refused).allows("relocate", (0, 8))


def test_everything_refused_leaves_no_move() -> None:
    s = SearchState.empty(1, 2, target_category=CSTAR).observed(free=[(0, 1)],
                                                                objects={(0, 0): "a"})
    keys = frozenset(k for a in valid_moves(s) if (k := s.move_key(a.kind, a.cells)))
    assert keys == {("relocate", "a", 0, 1), ("remove", "a", 0, -1)}
    assert valid_moves(replace_refused(s, keys)) == []
    assert move_out(replace_refused(s, keys), 0, None) is None


def replace_refused(s: SearchState, keys: frozenset) -> SearchState:
    from dataclasses import replace

    return replace(s, refused=keys)


def test_failed_targets_records_name_the_move_and_its_object() -> None:
    from bt_clutter.tasks.contextual import failed_move_key

    s = SearchState.empty(3, 3, target_category=CSTAR).observed(
        free=[(0, 1), (0, 2)], objects={(0, 0): "a"})
    assert failed_move_key(s, {"slot": "relocate", "target": [[0, 0], [0, 2]]}) == \
        ("relocate", "a", 0, 2)
    assert failed_move_key(s, {"slot": "remove", "target": [0, 0]}) == ("remove", "a", 0, -1)
    held = s.removed(0)
    assert failed_move_key(held, {"slot": "replace", "target": [0, 1]}) == \
        ("replace", "a", -1, 1)
    # not a move, an empty place, a malformed target: nothing to remember
    assert failed_move_key(s, {"slot": "categorize", "target": [[0, 0]]}) is None
    assert failed_move_key(s, {"slot": "remove", "target": [0, 1]}) is None
    assert failed_move_key(s, {"slot": "relocate", "target": [0, 0]}) is None
    assert failed_move_key(s, {"slot": "remove", "target": "x"}) is None


def test_an_object_the_robot_cannot_take_is_not_moved_from_that_cell_again() -> None:
    from bt_clutter.beliefs.search_state import TAKE
    from bt_clutter.tasks.contextual import failed_move_keys

    s = SearchState.empty(3, 3, target_category=CSTAR).observed(
        free=[(0, 1), (0, 2)], objects={(0, 0): "a"})
    attempt = {"slot": "relocate", "target": [[0, 0], [0, 2]]}
    assert failed_move_keys(s, attempt) == [("relocate", "a", 0, 2)]
    keys = failed_move_keys(s, {**attempt, "about": "object"})
    assert keys == [("relocate", "a", 0, 2), (TAKE, "a", 0, -1)]
    once = replace_refused(s, frozenset(keys[:1]))
    assert not once.allows("relocate", (0, 2)) and once.allows("relocate", (0, 1))
    assert once.allows("remove", (0,))
    never = replace_refused(s, frozenset(keys))
    assert not never.allows("relocate", (0, 1)) and not never.allows("remove", (0,))
    # in the planner's look-ahead, any move frees it again (what blocked it may move)
    from bt_clutter.planners.contextual import Action, apply

    moved = apply(never, Action("relocate", (0, 1)))
    assert (TAKE, "a", 0, -1) not in moved.refused and ("relocate", "a", 0, 2) in moved.refused
    # another object in that cell, or the same object elsewhere, may be taken
    other = SearchState.empty(3, 3, target_category=CSTAR).observed(
        free=[(0, 1), (0, 2)], objects={(0, 0): "b"})
    assert replace_refused(other, frozenset(keys)).allows("relocate", (0, 1))


def test_a_refusal_naming_what_was_in_the_way_lasts_until_that_object_moves() -> None:
    """A refusal ``about`` the object that names the cells in its way (``blocked_by``):
    moving another object does not free it, in the look-ahead; moving a blocker does."""
    from bt_clutter.beliefs.search_state import TAKE
    from bt_clutter.planners.contextual import Action, apply
    from bt_clutter.tasks.contextual import failed_move_keys

    s = SearchState.empty(3, 3, target_category=CSTAR).observed(
        free=[(0, 1), (2, 1)], objects={(0, 0): "a", (0, 2): "b", (1, 1): "c"})
    record = {"slot": "remove", "target": [1, 1], "about": "object", "blocked_by": [[0, 2]]}
    keys = failed_move_keys(s, record)
    assert keys == [("remove", "c", 4, -1), (TAKE, "c", 4, 2)]
    refused = replace_refused(s, frozenset(keys[1:]))
    assert not refused.allows("relocate", (4, 1)) and not refused.allows("remove", (4,))
    # moving "a", which was not in the way, changes nothing...
    after_a = apply(refused, Action("relocate", (0, 1)))
    assert not after_a.allows("relocate", (4, 7))
    # ...moving "b", which was, frees "c"
    after_b = apply(refused, Action("relocate", (2, 1)))
    assert after_b.allows("relocate", (4, 7)) and after_b.allows("remove", (4,))


def test_the_threshold_branch_fires_only_above_the_threshold() -> None:
    """Algorithm 2: reveal the likeliest cell when its P_Y *exceeds* the threshold."""
    from bt_clutter.planners.contextual import plan_branch

    b = belief(front_row(free_cols=(4,)).with_category("obj0", CSTAR))
    top = float(b.p_y.max())
    at = plan_branch(b, "contextual-mc", "threshold", threshold=top)
    assert not at.actions
    above = plan_branch(b, "contextual-mc", "threshold", threshold=float(np.nextafter(top, 0)))
    assert above.actions and above.branch == "threshold"
    assert int(np.argmax(b.p_y)) in b.state.reveal_order(above.actions[-1].cells[0])


def test_max_categorized_stops_categorizing_for_every_planner() -> None:
    from bt_clutter.planners.contextual import plan_branch

    b = belief(front_row(free_cols=(4,)).with_category("obj0", FOOD))
    free = plan_branch(b, "contextual-mc", "gain", max_categorized=0)
    assert any(a.kind == "categorize" for a in (*free.actions, *free.alternatives))
    capped = plan_branch(b, "contextual-mc", "gain", max_categorized=1)
    assert all(a.kind != "categorize" for a in (*capped.actions, *capped.alternatives))


def test_categorizing_an_object_updates_the_belief_to_the_new_evidence() -> None:
    """``with_categories`` re-infers from the new state's evidence: the object's origin
    variable is fixed to its category and the marginals are the exact ones given it."""
    from bt_clutter.cooccurrence.exact import exact_marginals
    from bt_clutter.cooccurrence.mrf import grid_mrf

    s = SearchState.empty(2, 3, target_category=CSTAR).observed(
        free=[(0, 1), (1, 1)], objects={(0, 0): "a", (0, 2): "b"})
    b = ContextualBelief.create(s, MODEL, method="exact")
    after = b.with_categories({"a": "Breakfast Food"})
    new = after.state.evidence()
    mrf = grid_mrf(MODEL, 2, 3)
    expected = exact_marginals(mrf, new.allowed(mrf.n_vars, mrf.n_states))
    assert after.inference.marginals[0, FOOD] == pytest.approx(1.0)
    assert np.allclose(after.inference.marginals, expected, atol=1e-9)
    assert not np.allclose(after.p_y, b.p_y, atol=1e-6)
