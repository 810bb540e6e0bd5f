"""grid.remove / grid.replace: one object held at most, replaced on a visible free cell."""

from __future__ import annotations

import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.perception.contextual import contextual_perception
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._search import GridActionParams
from bt_clutter.primitives.grid_hand import GridRemove, GridReplace
from bt_clutter.registry import default_registry
from bt_clutter.sim.contextual_grid import ContextualGridSpec, ContextualGridWorld

MODEL = default_context()


def setup():
    spec = ContextualGridSpec.from_layout(MODEL, ["4 . .", "5 . 2", "4 1 ."], target=(1, 0))
    w = ContextualGridWorld(spec, MODEL)
    return w, contextual_perception(w.observe(), None)


def execute(prim, w, plan) -> dict:
    gen = prim.execute(w.robot, plan)
    next(gen)
    with pytest.raises(StopIteration) as done:
        next(gen)
    return done.value.value


def test_registered() -> None:
    assert default_registry().get("primitive", "grid.remove").target is GridRemove
    assert default_registry().get("primitive", "grid.replace").target is GridReplace


def test_remove_then_replace() -> None:
    w, b = setup()
    out = execute(GridRemove(), w, GridRemove().plan(b, [0, 0], GridActionParams(duration=2.0)))
    assert out["removed"] == [0, 0] and w.held is not None and w.clock.now == 2.0
    b = contextual_perception(w.observe(), b)
    with pytest.raises(PrimitiveFailure) as err:
        GridRemove().plan(b, [0, 1], GridActionParams())
    assert err.value.reason == FailureReason.BLOCKED
    out = execute(GridReplace(), w, GridReplace().plan(b, [0, 2], GridActionParams()))
    assert out["replaced"] == [0, 2] and w.held is None
    assert w.metrics()["removals"] == 1 and w.metrics()["replacements"] == 1


def test_replace_needs_a_held_object_and_a_visible_free_cell() -> None:
    w, b = setup()
    with pytest.raises(PrimitiveFailure) as err:
        GridReplace().plan(b, [0, 2], GridActionParams())
    assert err.value.reason == FailureReason.NO_TARGET
    execute(GridRemove(), w, GridRemove().plan(b, [0, 1], GridActionParams()))
    b = contextual_perception(w.observe(), b)
    for cell, reason in (([0, 0], FailureReason.BLOCKED), ([2, 2], FailureReason.BLOCKED)):
        with pytest.raises(PrimitiveFailure) as e:
            GridReplace().plan(b, cell, GridActionParams())
        assert e.value.reason == reason


def test_remove_rejects_hidden_or_missing_objects() -> None:
    _, b = setup()
    for cell, reason in (([1, 0], FailureReason.NO_TARGET), ([0, 2], FailureReason.NO_TARGET),
                         (None, FailureReason.NO_TARGET)):
        with pytest.raises(PrimitiveFailure) as e:
            GridRemove().plan(b, cell, GridActionParams())
        assert e.value.reason == reason
