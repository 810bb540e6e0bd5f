"""``contextual_grid.replace``: put the object held in the second gripper on a visible free cell.

The target is the destination ``[row, col]``. ``plan`` checks on the belief
that an object is held (else FAILURE ``no_target``) and that the cell is known
free with nothing in front of it (else ``blocked``); ``execute`` takes
``duration`` simulated seconds, in one tick. Replacing reveals nothing (zero
gain in the thesis' planner), it frees the gripper for the next removal.

    >>> from bt_clutter.beliefs.search_state import SearchState
    >>> s = SearchState.empty(1, 2).observed(free=[(0, 1)], objects={(0, 0): "obj0"})
    >>> plan = GridReplace().plan(s.removed(0), [0, 1], GridActionParams())
    >>> plan.cell, plan.label, plan.duration
    ((0, 1), 'obj0', 1.0)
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
    parse_cell,
    search_state,
)
from bt_clutter.registry import register_primitive


@register_primitive("contextual_grid.replace", params=GridActionParams,
                    aliases=("grid.replace",),
                    doc="Put the held object on a visible free grid cell.")
class GridReplace(HandAction):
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
