"""The contracts between the parts: what a world, a robot, a primitive and a perception
pipeline must offer, as :class:`typing.Protocol` s that mypy checks.

The executive (loader, runner, nodes) knows these shapes only; every world
and robot implements them, so a tree runs on any world whose robot offers
what its primitives call. ``docs/contracts.md`` explains each with examples.

    World ──observe()──> Perception ──belief──> tree ──> Primitive.plan(belief)
      ^                                                        │
      └──── robot (ArmRobot | GridRobot) <── Primitive.execute(robot, plan)

Ground truth stays behind ``World.metrics`` (and test-only ``truth_*``
methods): trees, planners and primitives never call them.

Capabilities: what a world offers beyond :class:`World` is a small protocol each
(:class:`HasArm`, :class:`HasTray`, :class:`HasFrontReach`). A world factory
declares the ones it provides (``register_world(..., provides=(HasArm,))``), a
node or primitive the ones it needs (``requires=(HasArm,)``); the loader refuses a
tree that binds a node to a world without its capabilities, and a node reaches the
world typed, through ``ctx.world_as(HasArm)`` (``ctx.world_if(HasTray)`` for one it
can do without)::

    gripper = self.ctx.world_as(HasArm).robot.gripper
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, get_type_hints, runtime_checkable

import numpy as np

from bt_clutter.clock import SimClock
from bt_clutter.domain.gripper import GripperGeometry
from bt_clutter.domain.shelf import TrayLayout
from bt_clutter.domain.vectors import Point
from bt_clutter.params import Param
from bt_clutter.primitive import Execution, Plan
from bt_clutter.recording import NullRecorder

if TYPE_CHECKING:
    from bt_clutter.geometry.shelf import FrontReach


@runtime_checkable
class Robot(Protocol):
    """What every robot offers: a way to stop safely (the tree pre-empts primitives)."""

    def halt(self) -> None:
        """Stop now and hold still; never raises."""
        ...


@runtime_checkable
class ArmRobot(Robot, Protocol):
    """A manipulator with a parallel gripper (the pybullet Panda).

    Motions are generators: each ``next()`` advances the world by one control
    tick of simulated time, so a primitive yields once per tree tick. Every
    Cartesian motion is planned completely before the arm moves; an
    unreachable one raises ``PrimitiveFailure(UNREACHABLE)`` on the first
    ``next()`` with the arm still.
    """

    gripper: GripperGeometry  # fingertip geometry primitives plan with
    bins: Mapping[str, np.ndarray]  # a-priori drop positions per bin label
    sort_by: str  # the property the task sorts by ("color" | "size")

    def move_to(self, pos: Point, yaw: float = 0.0,
                speed: float = ..., approach: str = "down") -> Iterator[None]:
        """Straight line of the grasp target to ``pos``, hand pointing down at ``yaw``
        (``approach="front"``: gripper axis horizontal along +X, ``yaw`` about it)."""
        ...

    def move_through(self, waypoints: Sequence[Point],
                     yaw: float | Point = 0.0, speed: float = ...,
                     approach: str = "down") -> Iterator[None]:
        """Straight lines through ``waypoints`` (one yaw, or one per waypoint)."""
        ...

    def transit_to(self, pos: Point, yaw: float = 0.0,
                   speed_scale: float = ..., approach: str = "down") -> Iterator[None]:
        """Joint-space motion to a pose (the hand's path is not straight: keep it high)."""
        ...

    def go_home(self, lift_to: float = ...) -> Iterator[None]:
        """Lift, then move to the home pose out of the camera's view."""
        ...

    def at_home(self, tolerance: float = ...) -> bool: ...

    def wait(self, seconds: float) -> Iterator[None]:
        """Hold still for ``seconds`` of simulated time."""
        ...

    def open_gripper(self, width: float | None = None) -> Iterator[None]:
        """Open fully, or to ``width`` between the fingers."""
        ...

    def close_gripper(self, grasp: bool = True) -> Iterator[None]:
        """Close until the fingers stop; ``grasp=False`` closes them to push with."""
        ...

    def gripper_width(self) -> float:
        """Sensed distance between the fingers, metres."""
        ...

    def ee_pose(self, approach: str = "down") -> tuple[np.ndarray, float]:
        """Sensed grasp-target position and the hand's yaw about its ``approach`` axis."""
        ...

    def can_reach(self, pos: Point, yaw: float = 0.0, approach: str = "down") -> bool:
        """Whether IK reaches a hand pose; the world is left unchanged."""
        ...

    def check_lines(self, start: Point, segments: Sequence[tuple[Sequence[Point], float]],
                    approach: str = "down", speed: float = ...) -> None:
        """Plan a chain of straight-line motions from the hand at ``start`` without moving;
        raise ``PrimitiveFailure(UNREACHABLE)`` naming the first that cannot be followed."""
        ...


@runtime_checkable
class GridRobot(Robot, Protocol):
    """The robot of a grid world: moves one visible object at a time (thesis 3.2)."""

    def move(self, src: tuple[int, int], dst: tuple[int, int], duration: float) -> None:
        """Move the object at ``src`` to ``dst``; raises PrimitiveFailure when impossible."""
        ...


@runtime_checkable
class World(Protocol):
    """A simulated world the runner ticks a tree against.

    ``slot_metrics`` names, per primitive slot, the summary metric that counts
    its executions (e.g. ``{"spread": "spreads"}``); slots not named get
    ``<slot>_executions``. ``metrics()`` may report ``failures`` itself (the
    task's own definition, e.g. Table 2.1's empty + double grasps + lost
    objects); otherwise the runner counts primitive failures.
    """

    clock: SimClock
    robot: Any  # a Robot; primitives state the kind they need (ArmRobot, GridRobot)
    slot_metrics: ClassVar[Mapping[str, str]]

    def observe(self) -> Any:
        """Raw sensor data (a CameraFrame, a GridView); perception turns it into a belief."""
        ...

    def idle(self, seconds: float) -> None:
        """A tick in which nothing moved: advance the clock (and the physics) by ``seconds``."""
        ...

    def metrics(self) -> dict[str, Any]:
        """Ground-truth task metrics for the run summary (never used to decide)."""
        ...

    def log_to(self, recorder: NullRecorder) -> None:
        """Log the world's current state (camera, poses) to a recorder."""
        ...

    def close(self) -> None: ...


@runtime_checkable
class WorldExtras(Protocol):
    """What a World may offer besides the protocol above; the runner uses each part
    only when present (``getattr``), so a world offers any subset.

    ``scene_name`` names the scene or grid in the run summary; ``progress()`` is a
    short status of the task for the live progress line (ground truth is fine
    here: it is shown, never decided on; it must change nothing); ``blueprint()``
    is the rerun viewer layout its recordings open with
    (``bt_clutter.recording.default_blueprint`` otherwise); ``log_tick`` logs
    what moves between observations.
    """

    scene_name: str

    def progress(self) -> str:
        """E.g. ``"sorted 5/18, failures 1"`` or ``"cells known 9/12"``."""
        ...

    def blueprint(self) -> Any:
        """A ``rerun.blueprint.Blueprint``."""
        ...

    def log_tick(self, recorder: NullRecorder) -> None:
        """What moves between observations (an arm), logged every tick when recording."""
        ...


# ------------------------------------------------------------------ world capabilities


@runtime_checkable
class HasArm(Protocol):
    """A world whose robot is an arm with a parallel gripper.

    ``robot`` is an :class:`ArmRobot`; its ``gripper`` is the hand geometry grasp
    checks plan with (a world without one has no gripper to plan for)."""

    robot: ArmRobot


@runtime_checkable
class HasTray(Protocol):
    """A world with a holding tray beside its workspace.

    ``robot`` keeps the record of what it put on the tray
    (``primitives.remove.tray_contents``): the camera does not see the tray."""

    tray: TrayLayout
    robot: Any


@runtime_checkable
class HasFrontReach(Protocol):
    """A world that knows where its robot's front hand reaches into the shelf."""

    def front_reach(self) -> FrontReach:
        """The robot's reach table (IK among the shelf's boards; no object consulted)."""
        ...


class CapabilityError(RuntimeError):
    """A node reached for a capability the run's world does not provide."""


@functools.cache
def _typed_members(capability: type) -> tuple[tuple[str, type], ...]:
    """A capability's attributes whose annotation is a class (checked with isinstance)."""
    hints = get_type_hints(capability)
    return tuple((name, hint) for name, hint in hints.items()
                 if isinstance(hint, type) and hint is not Any
                 and (not issubclass(hint, Protocol)
                      or getattr(hint, "_is_runtime_protocol", False)))


def satisfies(world: object, capability: type) -> bool:
    """Whether ``world`` has ``capability``: its members, and for an attribute annotated
    with a class or a runtime protocol (``HasArm.robot: ArmRobot``) a value of it."""
    if world is None or not isinstance(world, capability):
        return False
    return all(isinstance(getattr(world, name), hint) for name, hint in _typed_members(capability))


def capability_summary(capability: type) -> str:
    """``HasArm (a world whose robot is an arm ...)``: a capability for messages."""
    doc = (capability.__doc__ or "").strip().split("\n")[0].rstrip(".")
    if doc.startswith("A ") or doc.startswith("An "):
        doc = doc[0].lower() + doc[1:]
    return f"{capability.__name__} ({doc})" if doc else capability.__name__


@runtime_checkable
class Primitive(Protocol):
    """A manipulation primitive: a pure planning step and a stepwise execution.

    ``params_type`` is the primitive's parameter dataclass (``register_primitive(...,
    params=...)`` sets it and the generated ``params``); the framework builds it from
    the tree's values, defaults filled, and ``plan`` gets the instance. ``plan`` reads
    only the belief (never the world), returns its typed plan (a :class:`Plan`
    subclass) and raises ``PrimitiveFailure`` when there is nothing sensible to do;
    ``execute`` is a generator that yields once per tick and may return an outcome
    dict. ``halt(robot)``, when defined, stops the robot safely on pre-emption.

    The older form (no ``params_type``: a ``params`` dict of Param, and
    ``plan(belief, target, **params)``) still runs, defaults filled as keywords.
    """

    params_type: ClassVar[type[Any]]
    params: ClassVar[Mapping[str, Param]]

    def plan(self, belief: Any, target: Any, params: Any) -> Plan: ...

    def execute(self, robot: Any, plan: Plan) -> Execution: ...


@runtime_checkable
class Perception(Protocol):
    """A perception pipeline: one observation (and the previous belief) -> a belief."""

    def __call__(self, observation: Any, previous: Any = None, **params: Any) -> Any: ...


def is_primitive_class(obj: object) -> bool:
    """True when ``obj`` is a class with callable ``plan`` and ``execute``."""
    return (
        isinstance(obj, type)
        and callable(getattr(obj, "plan", None))
        and callable(getattr(obj, "execute", None))
    )
