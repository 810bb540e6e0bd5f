"""grid.relocate: plan validates on the belief, execute moves in one tick."""

from __future__ import annotations

import pytest

from bt_clutter.perception.grid import grid_perception
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._search import GridActionParams
from bt_clutter.primitives.grid_relocate import GridRelocate
from bt_clutter.registry import default_registry
from bt_clutter.sim.grid_file import GridSpec
from bt_clutter.sim.grid_world import GridWorld


def _setup() -> tuple[GridWorld, object]:
    w = GridWorld(GridSpec(3, 3, ((0, 0), (1, 0), (1, 1))))
    return w, grid_perception(w.observe(), None)


def test_registered() -> None:
    assert default_registry().get("primitive", "grid.relocate").target is GridRelocate


def test_plan_and_execute() -> None:
    w, b = _setup()
    prim = GridRelocate()
    plan = prim.plan(b, [[0, 0], [0, 2]], GridActionParams(duration=2.0))
    gen = prim.execute(w.robot, plan)
    next(gen)
    assert w.objects.get((0, 2)) and w.clock.now == 2.0
    with pytest.raises(StopIteration) as done:
        next(gen)
    assert done.value.value == {"moved": [[0, 0], [0, 2]]}


@pytest.mark.parametrize("move,reason", [
    ([[1, 0], [0, 2]], FailureReason.UNREACHABLE),   # occluded object (known? no: unknown)
    ([[0, 1], [0, 2]], FailureReason.NO_TARGET),     # free cell, no object
    ([[0, 0], [2, 1]], FailureReason.BLOCKED),       # destination unknown / occluded
    ([[0, 0], [1, 1]], FailureReason.BLOCKED),       # destination occupied
    ([[0, 0], [0, 9]], FailureReason.UNREACHABLE),   # outside the grid
    ("nonsense", FailureReason.NO_TARGET),
    (None, FailureReason.NO_TARGET),
])
def test_plan_rejects_invalid_moves(move: object, reason: FailureReason) -> None:
    _, b = _setup()
    with pytest.raises(PrimitiveFailure) as err:
        GridRelocate().plan(b, move, GridActionParams())
    if move == [[1, 0], [0, 2]]:
        assert err.value.reason == FailureReason.NO_TARGET  # (1, 0) was never seen
    else:
        assert err.value.reason == reason
