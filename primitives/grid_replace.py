"""``grid.replace``: put the object held in the second gripper on a visible free cell.

The target is the destination ``[row, col]``. ``plan`` checks on the belief
that an object is held (else FAILURE ``no_target``) and that the cell is known
free with nothing in front of it (else ``blocked``); ``execute`` takes
``duration`` simulated seconds, in one tick. Replacing reveals nothing (zero
gain in the thesis' planner), it frees the gripper for the next removal.

    >>> from bt_clutter.beliefs.search_state import SearchState
    >>> s = SearchState.empty(1, 2).observed(free=[(0, 1)], objects={(0, 0): "obj0"})
    >>> GridReplace().plan(s.removed(0), [0, 1]).data
    {'dst': (0, 1), 'label': 'obj0', 'duration': 1.0}
"""

from __future__ import annotations

from typing import Any, ClassVar

from bt_clutter.params import Param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._search import check_visible_free, parse_cell, search_state
from bt_clutter.registry import register_primitive


@register_primitive("grid.replace", doc="Put the held object on a visible free grid cell.")
class GridReplace:
    params: ClassVar[dict[str, Param]] = {
        "duration": Param(float, 1.0, doc="simulated seconds the replacement takes"),
    }

    def plan(self, belief: Any, target: Any, duration: float = 1.0, **_: Any) -> Plan:
        state = search_state(belief, "grid.replace")
        if state.held is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object is held")
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no destination cell")
        dst = parse_cell(target)
        check_visible_free(state, dst)
        return Plan("grid.replace", list(dst), {"dst": dst, "label": state.held,
                                                "duration": float(duration)})

    def execute(self, robot: Any, plan: Plan) -> Execution:
        if robot is None:
            raise PrimitiveFailure(FailureReason.ERROR, "no robot")
        robot.replace(plan.data["dst"], plan.data["duration"])
        yield
        return {"replaced": list(plan.data["dst"]), "label": plan.data["label"]}
