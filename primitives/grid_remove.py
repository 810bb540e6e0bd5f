"""``grid.remove``: take a visible object out of the grid into the second gripper.

Thesis 4.4: there is nowhere to put a removed object, so the robot holds it in
one gripper and keeps the other free: at most one object is removed at a time.
The target is the object's cell ``[row, col]``. ``plan`` checks it on the
belief (a visible known object, nothing held yet — else FAILURE ``blocked``);
``execute`` takes ``duration`` simulated seconds, in one tick.

    >>> from bt_clutter.beliefs.search_state import SearchState
    >>> s = SearchState.empty(1, 2).observed(free=[(0, 1)], objects={(0, 0): "obj0"})
    >>> GridRemove().plan(s, [0, 0]).data
    {'src': (0, 0), 'label': 'obj0', 'duration': 1.0}
"""

from __future__ import annotations

from typing import Any, ClassVar

from bt_clutter.params import Param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._search import check_visible_object, parse_cell, search_state
from bt_clutter.registry import register_primitive


@register_primitive("grid.remove", doc="Hold a visible grid object in the second gripper.")
class GridRemove:
    params: ClassVar[dict[str, Param]] = {
        "duration": Param(float, 1.0, doc="simulated seconds the removal takes"),
    }

    def plan(self, belief: Any, target: Any, duration: float = 1.0, **_: Any) -> Plan:
        state = search_state(belief, "grid.remove")
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object to remove")
        src = parse_cell(target)
        label = check_visible_object(state, src)
        if state.held is not None:
            raise PrimitiveFailure(FailureReason.BLOCKED,
                                   f"the second gripper already holds {state.held!r}")
        return Plan("grid.remove", list(src), {"src": src, "label": label,
                                               "duration": float(duration)})

    def execute(self, robot: Any, plan: Plan) -> Execution:
        if robot is None:
            raise PrimitiveFailure(FailureReason.ERROR, "no robot")
        robot.remove(plan.data["src"], plan.data["duration"])
        yield
        return {"removed": list(plan.data["src"]), "label": plan.data["label"]}
