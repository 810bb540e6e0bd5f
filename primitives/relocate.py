"""``shelf_search.relocate``: front pick-and-place of one shelf object to a planned destination.

Thesis 3.4.1 (manipulation): "each move contains ... the point cloud to be
manipulated, its origin and destination pose, and the kind of action"; an
object the gripper can hold is picked up from the front and placed anywhere
in free space.

``plan`` (pure, on the :class:`~bt_clutter.beliefs.shelf.ShelfBelief`)
finds the move's object where the planner saw it (ids change between
observations), refuses one too wide for the gripper (``blocked``), and checks
on the belief that the open hand reaching for it, the object carried in to its
destination and the hand placing it meet no other object, and that the
destination is known-free space (``collision``).

``execute`` keeps the gripper axis along +X throughout, level (``approach="front"``)
where that hand reaches every pose and line of the motion, else pitched down
(``"front_pitched"``: deeper; ``collision`` when the pitched hand's housing, nearer
its fingers, would meet another perceived object):
it opens to the object's width plus a margin (the fingers fit between
neighbours), reaches in from in front of the shelf, closes, lifts the object
1.5 cm, pulls it out of the shelf, carries it sideways to in front of the
destination, pushes it in, lowers it, opens and pulls the hand out, then goes
home out of the camera's view. Every pose is checked for IK before the arm moves
(``unreachable`` with the arm still). Sensed failures: the fingers closing on
nothing (``empty_grasp``), the object falling out on the way (``dropped``).
Whether the object ended where planned is seen in the next observation
(the tree's ``move_landed``: ``slipped``). Outcome::

    {"object": 2, "kind": "pick", "destination": [0.55, -0.12], "grasp_width": 0.061}
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bt_clutter.contracts import ArmRobot
from bt_clutter.primitive import Execution
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._pick_place import (
    PickPlaceParams,
    PickPlacePlan,
    pick_and_place,
    pick_place_poses,
    plan_pick_place,
)
from bt_clutter.primitives._shelf import as_move, find_object, require_shelf_belief
from bt_clutter.registry import register_primitive


@register_primitive("shelf_search.relocate", params=PickPlaceParams,
                    aliases=("panda.relocate",))
class Relocate(ArmPrimitive):
    """Pick a shelf object from the front and place it at the move's destination."""

    targets = ("move",)

    def plan(self, belief: Any, target: Any, params: PickPlaceParams) -> PickPlacePlan:
        belief = require_shelf_belief(belief)
        move = as_move(target)
        obj = find_object(belief, move.source_lo, move.source_hi)
        dest = (np.asarray(move.dest_lo[:2]) + np.asarray(move.dest_hi[:2])) / 2.0
        return plan_pick_place("shelf_search.relocate", belief, obj, dest, params,
                               PickPlacePlan, approach=move.approach)

    def execute(self, robot: ArmRobot, plan: PickPlacePlan) -> Execution:
        width = yield from pick_and_place(robot, plan, pick_place_poses(plan), plan.source,
                                          plan.destination)
        if plan.params.return_home:
            yield from robot.go_home()
        return {"object": plan.object, "kind": "pick", "destination": plan.dest_xy,
                "grasp_width": width}
