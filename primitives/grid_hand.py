"""``contextual_grid.remove`` and ``contextual_grid.replace``: the second gripper's actions.

Thesis 4.4: there is nowhere to put a removed object, so the robot holds it in
one gripper and keeps the other free: at most one object is removed at a time.
Both take a cell ``[row, col]`` and ``execute`` in ``duration`` simulated
seconds, in one tick (:class:`~bt_clutter.primitives._search.HandAction`).

- remove: the target is the object's cell. ``plan`` checks it on the belief (a
  visible known object, nothing held yet — else FAILURE ``blocked``).
- replace: the target is the destination. ``plan`` checks that an object is held
  (else FAILURE ``no_target``) and that the cell is known free with nothing in
  front of it (else ``blocked``). Replacing reveals nothing (zero gain in the
  thesis' planner), it frees the gripper for the next removal.

    >>> from bt_clutter.beliefs.search_state import SearchState
    >>> s = SearchState.empty(1, 2).observed(free=[(0, 1)], objects={(0, 0): "obj0"})
    >>> plan = GridRemove().plan(s, [0, 0], GridActionParams())
    >>> plan.cell, plan.label, plan.duration
    ((0, 0), 'obj0', 1.0)
    >>> GridReplace().plan(s.removed(0), [0, 1], GridActionParams()).cell
    (0, 1)
"""

from __future__ import annotations

from typing import Any

from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives._search import (
    GridActionParams,
    HandAction,
    HandPlan,
    SearchRobot,
    check_visible_free,
    check_visible_object,
    parse_cell,
    search_state,
)
from bt_clutter.registry import register_primitive


@register_primitive("contextual_grid.remove", params=GridActionParams, aliases=("grid.remove",),
                    doc="Hold a visible grid object in the second gripper.")
class GridRemove(HandAction):
    targets = ("action", "cell")
    outcome_key = "removed"

    def plan(self, belief: Any, target: Any, params: GridActionParams) -> HandPlan:
        state = search_state(belief, "contextual_grid.remove")
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object to remove")
        src = parse_cell(target)
        label = check_visible_object(state, src)
        if state.held is not None:
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"the second gripper already holds {state.held!r}")
        return HandPlan("contextual_grid.remove", list(src), cell=src, label=label,
                        duration=params.duration)

    def act(self, robot: SearchRobot, plan: HandPlan) -> None:
        robot.remove(plan.cell, plan.duration)


@register_primitive("contextual_grid.replace", params=GridActionParams,
                    aliases=("grid.replace",),
                    doc="Put the held object on a visible free grid cell.")
class GridReplace(HandAction):
    targets = ("action", "cell")
    outcome_key = "replaced"

    def plan(self, belief: Any, target: Any, params: GridActionParams) -> HandPlan:
        state = search_state(belief, "contextual_grid.replace")
        if state.held is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object is held")
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no destination cell")
        dst = parse_cell(target)
        check_visible_free(state, dst)
        return HandPlan("contextual_grid.replace", list(dst), cell=dst, label=state.held,
                        duration=params.duration)

    def act(self, robot: SearchRobot, plan: HandPlan) -> None:
        robot.replace(plan.cell, plan.duration)
