"""The contextual grid world: sampled from the MRF, seen from the front, one object held."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.sim.contextual_grid import ContextualGridSpec, ContextualGridWorld, sample_spec

MODEL = default_context()


def hand_built() -> ContextualGridWorld:
    # back row first: categories 1..5; target (5: Breakfast Drinks) at (1, 0), depth 1
    spec = ContextualGridSpec.from_layout(MODEL, ["4 . .", "5 . 2", "4 1 ."], target=(1, 0))
    return ContextualGridWorld(spec, MODEL)


def test_sampled_world_meets_its_constraints_and_is_seeded() -> None:
    a = sample_spec(MODEL, 4, 5, objects=15, depth=3, seed=4)
    b = sample_spec(MODEL, 4, 5, objects=15, depth=3, seed=4)
    assert a == b and len(a.objects) == 15 and a.depth(a.target) == 3
    assert a.objects[a.target].label == "target"
    assert a.sweeps >= 200
    names = {o.name for o in a.objects.values()}
    assert len(names) == 15  # every object gets its own name
    c = sample_spec(MODEL, 4, 5, objects=(14, 16), depth=1, seed=5)
    assert 14 <= len(c.objects) <= 16 and c.depth(c.target) == 1


def test_impossible_constraints_fail_clearly() -> None:
    with pytest.raises(ValueError, match="a target at depth 3 needs more than 2 rows"):
        sample_spec(MODEL, 2, 2, objects=4, depth=3, seed=0, max_chains=2, max_sweeps=210)
    # within the prior's reach, but every full 2x2 grid has a full front row: unsolvable
    with pytest.raises(ValueError, match="no world"):
        sample_spec(MODEL, 2, 2, objects=4, depth=1, seed=0, max_chains=2, max_sweeps=210)


def test_view_is_the_front_layer_with_the_task() -> None:
    w = hand_built()
    v = w.observe()
    assert set(v.objects) == {(0, 0), (0, 1), (1, 2)}
    assert v.free == {(0, 2)}
    assert v.target_category == "Breakfast Drinks" and v.held is None
    assert "target" not in v.objects.values()
    assert w.target_depth() == 1


def test_remove_holds_one_object_and_replace_puts_it_back() -> None:
    w = hand_built()
    w.observe()
    w.robot.remove((0, 0), 1.0)
    v = w.observe()
    assert v.held is not None and v.objects[(1, 0)] == "target"
    with pytest.raises(PrimitiveFailure) as err:
        w.robot.remove((0, 1), 1.0)
    assert err.value.reason == FailureReason.BLOCKED
    w.robot.replace((0, 0), 1.0)
    assert w.observe().held is None
    assert w.metrics()["moves"] == 2 and w.metrics()["target_found"]
    assert w.clock.now == 2.0


@pytest.mark.parametrize("act,reason", [
    (lambda r: r.move((1, 0), (0, 2), 1.0), FailureReason.UNREACHABLE),  # hidden object
    (lambda r: r.move((0, 0), (2, 2), 1.0), FailureReason.BLOCKED),  # hidden destination
    (lambda r: r.move((0, 2), (0, 2), 1.0), FailureReason.EMPTY_GRASP),  # nothing there
    (lambda r: r.replace((0, 2), 1.0), FailureReason.NO_TARGET),  # nothing held
    (lambda r: r.photograph("target"), FailureReason.UNREACHABLE),  # not visible
])
def test_invalid_actions_fail_with_reasons(act, reason) -> None:
    w = hand_built()
    with pytest.raises(PrimitiveFailure) as err:
        act(w.robot)
    assert err.value.reason == reason


def test_photograph_and_service_wait() -> None:
    w = hand_built()
    label = w.observe().objects[(0, 1)]
    img = w.robot.photograph(label)
    assert img.category == "Mugs & Glasses" and img.name == "red mug"
    w.robot.wait_for_service(90.0, 0.18)
    m = w.metrics()
    assert m["photographs"] == 1 and m["service_seconds"] == 90.0 and m["service_cost"] == 0.18
    assert w.clock.now == 90.0


def test_image_marks_unseen_cells_darker() -> None:
    w = hand_built()
    w.observe()
    img = w.image()
    assert img.shape == (3 * 24, 3 * 24, 3)
    seen, unseen = img[3 * 24 - 12, 12], img[12, 12]  # (0,0) seen; (2,0) unseen
    assert int(seen.sum()) > int(unseen.sum())
    assert np.array_equal(w.image(), img)
