"""What a manipulation primitive returns and raises: its Plan and its failure reasons.

A primitive (the :class:`~bt_clutter.contracts.Primitive` protocol) is a pure
planning step and an execution step::

    class Nudge:
        params = {"distance": Param(float, 0.05)}

        def plan(self, belief, target, **params) -> Plan:
            if target is None:
                raise PrimitiveFailure(FailureReason.NO_TARGET, "nothing to nudge")
            return Plan("nudge", target, {"distance": params["distance"]})

        def execute(self, robot, plan):
            yield from robot.push_along([...])   # one tree tick per yield
            return {"moved": True}               # optional outcome

``plan`` never touches the world, so it is unit-tested on hand-made beliefs.
``execute`` is a generator: the generic tree node
(:class:`bt_clutter.nodes.primitive_action.PrimitiveAction`) advances it by one
step per tick (RUNNING), turns its return value into the outcome on the
blackboard, and turns a :class:`PrimitiveFailure` into FAILURE with the reason.
Primitives may define ``halt(robot)`` to stop the robot safely when the tree
pre-empts them.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class FailureReason(StrEnum):
    """Why a primitive failed; trees branch on it and metrics count it."""

    UNREACHABLE = "unreachable"
    EMPTY_GRASP = "empty_grasp"
    DOUBLE_GRASP = "double_grasp"
    OBJECT_LOST = "object_lost"
    NO_TARGET = "no_target"
    BLOCKED = "blocked"
    TIMEOUT = "timeout"
    ERROR = "error"
    # Shelf search (thesis 3.4): the moved object did not end within tolerance of its
    # destination (sensed from the next observation); the planned path would hit
    # something; the object fell out of the gripper.
    SLIPPED = "slipped"
    COLLISION = "collision"
    DROPPED = "dropped"


# What ``execute`` returns: a generator yielding once per tick, returning an outcome.
Execution = Generator[None, None, Any]


class PrimitiveFailure(Exception):
    """Raised by ``plan`` or ``execute`` when the primitive cannot do its job."""

    def __init__(self, reason: FailureReason | str, detail: str = "") -> None:
        self.reason = FailureReason(reason)
        self.detail = detail
        super().__init__(f"{self.reason.value}: {detail}" if detail else self.reason.value)


@dataclass
class Plan:
    """What ``plan`` decided: which primitive, on what, and its geometry."""

    primitive: str
    target: Any
    data: dict[str, Any] = field(default_factory=dict)
