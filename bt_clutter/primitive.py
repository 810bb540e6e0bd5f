"""What a manipulation primitive returns and raises: its Plan and its failure reasons.

A primitive (the :class:`~bt_clutter.contracts.Primitive` protocol) is a pure
planning step and an execution step. Its parameters are one dataclass (each
default declared once, :func:`bt_clutter.params.param`); the framework builds
the instance from the tree's values, defaults filled, and passes it to
``plan``. Its plan is a typed dataclass too, a subclass of :class:`Plan`::

    @dataclass(frozen=True)
    class NudgeParams:
        distance: float = param(0.05, doc="how far to push", minimum=0.0, unit="m")

    @dataclass(kw_only=True)
    class NudgePlan(Plan):
        start: np.ndarray
        end: np.ndarray
        params: NudgeParams

    @register_primitive("x.nudge", params=NudgeParams, requires=(HasArm,))
    class Nudge:
        def plan(self, belief, target, params: NudgeParams) -> NudgePlan:
            if target is None:
                raise PrimitiveFailure(FailureReason.NO_TARGET, "nothing to nudge")
            start = np.asarray(target.centroid)
            end = start + np.array([params.distance, 0.0, 0.0])
            return NudgePlan("x.nudge", target, start=start, end=end, params=params)

        def execute(self, robot: ArmRobot, plan: NudgePlan) -> Execution:
            yield from robot.close_gripper(grasp=False)  # ArmRobot's methods only
            yield from robot.move_to(plan.start)   # one tree tick per yield
            yield from robot.move_to(plan.end)
            yield from robot.go_home()
            return {"moved": True}                 # optional outcome

        def halt(self, robot: ArmRobot) -> None:   # optional: on pre-emption
            robot.halt()

``plan`` never touches the world, so it is unit-tested on hand-made beliefs
(``Nudge().plan(belief, target, NudgeParams(distance=0.1))``). A complete,
type-checked version of this example, and the tutorial from an empty folder to an
installed plugin, are in ``docs/primitives.md`` (``docs/examples/arm_push.py``;
``bt-clutter init plugin DIR`` writes a plugin package to start from).
``execute`` is a generator: the generic tree node
(:class:`bt_clutter.nodes.primitive_action.PrimitiveAction`) advances it by one
step per tick (RUNNING), turns its return value into the outcome on the
blackboard, and turns a :class:`PrimitiveFailure` into FAILURE with the reason.
Primitives may define ``halt(robot)`` to stop the robot safely when the tree
pre-empts them. A primitive instance serves every node bound to its slot; one that
keeps state per node (``testing.scripted``'s sequence of outcomes) asks
:func:`planning_node` which node it plans for.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Generator, Iterator, Mapping, Sequence
from contextvars import ContextVar
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from bt_clutter.params import build_params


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


# The kinds of target a primitive acts on; a primitive class declares the ones it accepts
# in ``targets`` (listed by ``bt-clutter nodes``; the loader checks a reference written in
# the tree against them). A tree gives a target as a blackboard key (its kind known only
# when the tree runs) or as a reference written in place: ``{object: ID}`` is an
# ``object`` (a shelf object or a tabletop brick, by its belief id), ``{object: target}``
# the ``target``, ``{region: ID}`` a ``region``, ``{cell: [ROW, COL]}`` a ``cell``.
TARGET_KINDS: dict[str, str] = {
    "move": "a planned move (the shelf planner's Move or its dict, from the blackboard)",
    "object": "a perceived object by its belief id: {object: ID} (a shelf object, a brick)",
    "target": "the search target, once perceived: {object: target}",
    "tray_record": "what a remove to the holding tray returned (its slot and size)",
    "grasp": "a grasp perception checked (an item of list_pickable's list)",
    "brick": "a perceived brick of the tabletop belief",
    "region": "a perceived region of bricks: {region: ID}, or the region itself",
    "perturbation": "a chosen perturbation (a region and how to disturb it)",
    "cell": "a grid cell: {cell: [ROW, COL]} or [ROW, COL] (a list of them: several)",
    "action": "a contextual-search action (a cell of the grid, or an object of the shelf)",
    "none": "no target: the primitive chooses from the belief",
}


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def reference_kind(reference: Any) -> str | None:
    """The kind of a target reference written in a tree (``{object: target}`` ->
    ``target``, ``{object: 3}`` -> ``object``, ``{region: 2}`` -> ``region``,
    ``{cell: [0, 1]}`` -> ``cell``), None when it is no reference."""
    if not isinstance(reference, Mapping) or len(reference) != 1:
        return None
    (key, value), = reference.items()
    if key == "object":
        return "target" if value == "target" else "object" if _whole(value) else None
    if key == "region":
        return "region" if _whole(value) else None
    if key == "cell" and isinstance(value, list | tuple) and len(value) == 2 \
            and all(_whole(v) for v in value):
        return "cell"
    return None


def referenced(target: Any, key: str) -> Any:
    """The value of a ``{key: value}`` reference (``{object: 3}`` -> 3 for ``object``),
    or ``target`` itself when it is no such reference: what primitives resolve."""
    if isinstance(target, Mapping) and len(target) == 1 and key in target:
        return target[key]
    return target


def accepted_targets(primitive: Any) -> tuple[str, ...]:
    """The target kinds a primitive (class or instance) declares; () when it says none."""
    return tuple(getattr(primitive, "targets", ()) or ())


# What ``execute`` returns: a generator yielding once per tick, returning an outcome.
Execution = Generator[None, None, Any]


class PrimitiveFailure(Exception):
    """Raised by ``plan`` or ``execute`` when the primitive cannot do its job."""

    def __init__(self, reason: FailureReason | str, detail: str = "", *,
                 about: str = "", blocked_by: Sequence[Any] = ()) -> None:
        self.reason = FailureReason(reason)
        self.detail = detail
        # What the failure is about, when not just this attempt: "object" (the object
        # cannot be taken from where it stands, wherever it was to go). The primitive node
        # copies it into its ``failed_targets`` record, for planners that remember refusals.
        self.about = about
        # What was in the way, as targets of the primitive's world (cells on a grid or
        # shelf): until one of them moves, trying again is refused again.
        self.blocked_by = list(blocked_by)
        super().__init__(f"{self.reason.value}: {detail}" if detail else self.reason.value)


@dataclass
class Plan:
    """What ``plan`` decided: which primitive, on what, and its geometry.

    A primitive's own plan is a subclass with typed fields (``@dataclass(kw_only=True)``)
    and leaves ``data`` empty; ``data`` is the untyped carrier of the older form."""

    primitive: str
    target: Any
    data: dict[str, Any] = field(default_factory=dict)

    def fields(self) -> dict[str, Any]:
        """What the plan holds besides ``primitive`` and ``target``: the typed fields (not
        copied), then ``data`` (recording, logging)."""
        typed = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                 if f.name not in ("primitive", "target", "data")}
        return {**typed, **self.data}


def primitive_params(primitive: Any, values: Mapping[str, Any] | None = None) -> Any:
    """The parameter instance ``primitive.plan`` takes: its ``params_type`` built from the
    tree's ``values`` (defaults filled), or None for an older-form primitive."""
    params_type = getattr(primitive, "params_type", None)
    return None if params_type is None else build_params(params_type, values or {})


_PLANNING_NODE: ContextVar[str | None] = ContextVar("bt_clutter_planning_node", default=None)


def planning_node() -> str | None:
    """The unique path of the tree node whose primitive is planning now (None outside
    :func:`plan_primitive`, or when the caller named no node)."""
    return _PLANNING_NODE.get()


@contextlib.contextmanager
def _planning_for(node: str | None) -> Iterator[None]:
    token = _PLANNING_NODE.set(node)
    try:
        yield
    finally:
        _PLANNING_NODE.reset(token)


def plan_primitive(primitive: Any, belief: Any, target: Any,
                   values: Mapping[str, Any] | None = None, node: str | None = None) -> Plan:
    """``primitive.plan`` with its parameters built from ``values`` by the framework; an
    older-form primitive (a ``params`` dict, no ``params_type``) gets them as keywords,
    defaults filled. ``node`` (the calling node's path) is what :func:`planning_node`
    returns meanwhile."""
    with _planning_for(node):
        return _plan(primitive, belief, target, values)


def _plan(primitive: Any, belief: Any, target: Any, values: Mapping[str, Any] | None) -> Plan:
    params = primitive_params(primitive, values)
    if params is not None:
        result: Plan = primitive.plan(belief, target, params)
        return result
    declared = getattr(primitive, "params", None) or {}
    filled = {k: p.default for k, p in declared.items() if not p.required}
    filled.update(values or {})
    result = primitive.plan(belief, target, **filled)
    return result
