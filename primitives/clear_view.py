"""``tabletop.clear_view``: move the arm home, out of the camera's view.

Picks with ``return_home: false`` (``trees/sort.yaml`` picks every pickable brick
in a row) leave the arm above the bins; the next observation needs it out of the
camera's view. There is nothing to plan on the belief: the plan is empty, and
the execution goes home unless the arm is there already (then it succeeds in the
same tick). It moves no object, so the run does not count it among its
``manipulations`` (``manipulates = False``)::

    primitives: {clear_view: tabletop.clear_view}
    ...
    - primitive: {slot: clear_view}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from bt_clutter.contracts import ArmRobot
from bt_clutter.primitive import Execution, Plan
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.registry import register_primitive


@dataclass(frozen=True)
class ClearViewParams:
    """None: going home has nothing to set."""


@register_primitive("tabletop.clear_view", params=ClearViewParams)
class ClearView(ArmPrimitive):
    """Move the arm home, out of the camera's view (at once when it is there)."""
    targets = ("none",)

    manipulates: ClassVar[bool] = False

    def plan(self, belief: Any, target: Any, params: ClearViewParams) -> Plan:
        return Plan("tabletop.clear_view", target)

    def execute(self, robot: ArmRobot, plan: Plan) -> Execution:
        if robot.at_home():
            return
        yield from robot.go_home()
