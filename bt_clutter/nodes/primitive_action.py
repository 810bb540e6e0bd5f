"""``primitive``: the one behaviour that runs any manipulation primitive.

    - primitive: {slot: tumble, target: region, axis: x}

``initialise`` plans on the belief (pure), ``update`` advances the execution
generator one step per tick (RUNNING), ``terminate`` closes the generator and
halts the robot when the tree pre-empts the primitive. A
:class:`~bt_clutter.primitive.PrimitiveFailure` becomes FAILURE with its
reason as the feedback message, written to ``last_failure`` for the tree to
branch on (a later success clears it) and counted per slot for the run's metrics.
``target`` names a blackboard key, or is a target reference written in the tree and
passed as it is (``target: {object: target}``, the shelf search's target once seen;
``{object: 3}``, a perceived object by id). A primitive given a ``target`` also appends ``{slot, reason, target}``
(and ``about`` and ``blocked_by``, when the failure says what it is about and what was in
its way) to ``failed_targets``, the run's record of what failed on which target, oldest
first: a success does not clear it, so a planner still sees a move refused
before a fallback succeeded. Any other exception
(a bug in the primitive) is the failure reason ``error``: the tree sees it in
``last_failure`` like any other failure, it is counted, and logged as an error.
Every execution, as it ends (succeeded, failed, halted), is appended to the run's
``calls`` (:class:`~bt_clutter.context.PrimitiveCall`: slot, target, outcome, reason,
ticks), which tests of trees read (:mod:`bt_clutter.testing`).

The primitive's ``plan`` gets its parameter dataclass built from the other params:
:func:`~bt_clutter.primitive.plan_primitive`. At load time the node's ``on_load``
hook checks those options against the parameters of the primitive bound to its slot
(filling their defaults) and records the slot's use, so a slot nothing binds is
reported at the node.

When recording, the plan is logged under ``world/primitive``: its text (``plan``),
the path through the 3D points of its fields (``Plan.fields``) in order (``path``: approach,
grasp, lift; a push's start and end; waypoints) and the target (``target``).
"""

from __future__ import annotations

import dataclasses
import traceback
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
from py_trees.common import Status

from bt_clutter.context import PrimitiveCall
from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.primitive import (
    FailureReason,
    Plan,
    PrimitiveFailure,
    accepted_targets,
    plan_primitive,
    reference_kind,
)
from bt_clutter.registry import register_node
from bt_clutter.values import as_text, structured
from bt_clutter.yamlsrc import YList

if TYPE_CHECKING:
    from bt_clutter.loading.hooks import NodeLoad


def plan_points(value: Any) -> list[np.ndarray]:
    """The 3D points in a plan's data, in the order they are written."""
    if isinstance(value, np.ndarray) and value.shape == (3,):
        return [value.astype(float)]
    if isinstance(value, list | tuple) and len(value) == 3 and all(
            isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)
            for v in value):
        return [np.asarray(value, dtype=float)]
    if isinstance(value, np.ndarray) and value.ndim == 2 and value.shape[1] == 3:
        return [row.astype(float) for row in value]
    if isinstance(value, list | tuple):
        return [p for item in value for p in plan_points(item)]
    if isinstance(value, dict):
        return [p for item in value.values() for p in plan_points(item)]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return [p for f in dataclasses.fields(value) for p in plan_points(getattr(value, f.name))]
    return []


def target_point(target: Any) -> np.ndarray | None:
    """Where a plan's target is (a brick's centroid, a region's centre), if it says."""
    for attr in ("centroid", "center"):
        value = getattr(target, attr, None)
        if value is not None:
            point = np.asarray(value, dtype=float).reshape(-1)
            if point.shape == (3,):
                return point
    return None


def bind_slot(load: NodeLoad) -> None:
    """Load hook: the options beyond ``slot``, ``target`` and ``belief`` are the bound
    primitive's parameters (checked against its ``params``, defaults filled; each element
    of a list by the parameter's ``item_choices``/``item_check``, at its position); the
    slot must be bound by the time the whole tree is loaded."""
    slot = load.params.get("slot")
    if not isinstance(slot, str):
        return
    check_reference(load)
    cls = load.primitive(slot)
    if cls is not None:
        specs = getattr(cls, "params", {}) or {}
        owner = f"primitive slot {slot!r}"
        load.check_extra_params(specs, owner)
        for key, spec in specs.items():
            check_list_items(load, key, spec, owner)
        check_target_kind(load, slot, cls)
    load.use_slot(slot, load.value("slot"))


def check_reference(load: NodeLoad) -> None:
    """A ``target`` written as a mapping must be a target reference."""
    target = load.params.get("target")
    if isinstance(target, dict) and reference_kind(target) is None:
        load.problem(load.value("target"), "a target reference is {object: target} (the "
                     "search target), {object: ID} (a perceived object or brick), "
                     f"{{region: ID}} or {{cell: [ROW, COL]}}, got {target!r}")


def check_target_kind(load: NodeLoad, slot: str, cls: type) -> None:
    """A reference written in the tree, of a kind the bound primitive does not take."""
    kind = reference_kind(load.params.get("target"))
    accepted = accepted_targets(cls)
    if kind is None or not accepted or kind in accepted:
        return
    (key, value), = load.params["target"].items()
    load.problem(load.value("target"), f"primitive slot {slot!r} takes targets "
                 f"{', '.join(accepted)}; {{{key}: {value}}} "
                 f"is a{'n' if kind[0] in 'aeiou' else ''} {kind}")


def check_list_items(load: NodeLoad, key: str, spec: Param, owner: str) -> None:
    """Each element of the list parameter ``key``, checked; a problem points at it."""
    value = load.params.get(key)
    if not isinstance(value, list) or key not in load.params or spec.check(value):
        return
    written = load.value(key)
    for index, item in enumerate(value):
        error = spec.check_item(item)
        if error:
            where = written.items[index] if isinstance(written, YList) \
                and index < len(written) else written
            load.problem(where, f"{owner}: {key}[{index}] {error}")


@register_node(
    "primitive",
    params={
        "slot": Param(str, doc="primitive slot bound in the tree's `primitives:` section"),
        "target": Param((str, dict), None, "blackboard key holding the target, or a target "
                        "reference written in the tree ({object: target}: the search target; "
                        "{object: ID}: a perceived object or brick; {region: ID}; {cell: "
                        "[ROW, COL]}); null: the primitive picks"),
        "belief": Param(str, "belief", "blackboard key holding the belief"),
    },
    reads=("$belief?", "$target", "failed_targets?"),
    writes=("last_outcome", "last_failure", "failed_targets"),
    open_params=True,
    on_load=bind_slot,
    doc="Plan and execute the primitive bound to `slot`; other params are its parameters.",
)
class PrimitiveAction(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        self.slot: str = params["slot"]
        self.options = {k: v for k, v in params.items() if k not in ("slot", "target", "belief")}
        self._execution: Iterator[None] | None = None
        self._failure: PrimitiveFailure | None = None
        self._plan: Plan | None = None
        self._target: Any = None
        self._started = 0

    @staticmethod
    def display_name(params: dict[str, Any]) -> str:
        """Default node name: the slot and its options, e.g. ``tumble(axis=x)``."""
        options = ", ".join(f"{k}={v}" for k, v in params.items()
                            if k not in ("slot", "target", "belief") and v is not None)
        return f"{params.get('slot')}({options})" if options else str(params.get("slot"))

    def _target_value(self) -> Any:
        """The target: a reference written in the tree as it is, else the blackboard key's value."""
        target = self.params.get("target")
        if isinstance(target, dict):
            return dict(target)
        return self.read(target, None) if target else None

    @property
    def primitive(self) -> Any:
        return self.ctx.primitives[self.slot]

    def _stats(self) -> dict[str, Any]:
        return self.ctx.run.primitive_stats.setdefault(
            self.slot, {"executions": 0, "successes": 0, "failures": {}, "plan_failures": 0}
        )

    def _crash(self, exc: Exception, where: str) -> PrimitiveFailure:
        """A primitive that raised something other than PrimitiveFailure: reason ``error``."""
        detail = f"{type(exc).__name__} in {where}: {exc}"
        event = self.ctx.event(self, "error", f"primitive {self.slot!r} crashed: {detail}")
        if self.ctx.recorder.enabled:
            trace = "".join(traceback.format_exception(exc, limit=-8))
            self.ctx.recorder.text("bt/errors", f"{event.node}: {detail}\n{trace}", level="ERROR")
        return PrimitiveFailure(FailureReason.ERROR, detail)

    def initialise(self) -> None:
        self._execution, self._failure, self._plan = None, None, None
        self._target, self._started = None, self.ctx.run.tick
        stats = self._stats()
        try:
            belief = self.read(self.params.get("belief", "belief"), None)
            target = self._target_value()
            self._target = target
            self._plan = plan_primitive(self.primitive, belief, target, self.options,
                                        node=self.ctx.run.node_path(self))
            self._log_plan("planned")
            robot = self.ctx.world.robot if self.ctx.world is not None else None
            self._execution = iter(self.primitive.execute(robot, self._plan))
            stats["executions"] += 1  # counted once planning succeeded: a manipulation
        except PrimitiveFailure as failure:
            self._failure = failure
        except Exception as exc:
            self._failure = self._crash(exc, "plan" if self._plan is None else "execute")

    def update(self) -> Status:
        if self._failure is None and self._execution is not None:
            try:
                next(self._execution)
                return Status.RUNNING
            except StopIteration as done:
                self._execution = None
                self.write("last_outcome", done.value)
                self.write("last_failure", None)
                self._stats()["successes"] += 1
                self.feedback_message = ""
                self._record_call("success")
                self._log_plan("succeeded")
                return Status.SUCCESS
            except PrimitiveFailure as raised:
                self._failure = raised
            except Exception as exc:
                self._failure = self._crash(exc, "execute")
        failure = self._failure or PrimitiveFailure("error", "primitive did not start")
        if self._execution is None and self._plan is None:
            self._stats()["plan_failures"] += 1
        self._execution = None
        counts = self._stats()["failures"]
        counts[failure.reason.value] = counts.get(failure.reason.value, 0) + 1
        self.write("last_failure", failure.reason.value)
        if self.params.get("target"):
            record = {"slot": self.slot, "reason": failure.reason.value,
                      "target": self._target_value()}
            if failure.about:
                record["about"] = failure.about
            if failure.blocked_by:
                record["blocked_by"] = failure.blocked_by
            self.write("failed_targets", [*self.read("failed_targets", []), record])
        self._log_plan(f"failed: {failure}")
        self._record_call("failure", failure)
        return self.fail(str(failure))

    def _record_call(self, outcome: str, failure: PrimitiveFailure | None = None) -> None:
        run = self.ctx.run
        implementation = run.bindings.get(self.slot) or type(self.primitive).__name__
        run.calls.append(PrimitiveCall(
            self.slot, implementation, self._target, outcome,
            failure.reason.value if failure else None, run.tick, run.node_path(self),
            self._started, str(failure) if failure else ""))

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self._execution is not None:
            close = getattr(self._execution, "close", None)
            self._execution = None
            self._log_plan("halted")
            self._record_call("halted")
            if callable(close):
                close()
            halt = getattr(self.primitive, "halt", None)
            if callable(halt) and self.ctx.world is not None:
                halt(self.ctx.world.robot)

    def _log_plan(self, state: str) -> None:
        recorder = self.ctx.recorder
        if not recorder.enabled or self._plan is None:
            return
        plan = self._plan
        text = (f"# {self.slot} ({plan.primitive}): {state}\n\n"
                f"target: {as_text(structured(plan.target))[:300]}\n\n" + as_text(plan.fields()))
        recorder.document("world/primitive/plan", text)
        if state != "planned":
            return
        points = plan_points(plan.fields())
        if len(points) >= 2:
            recorder.strips("world/primitive/path", [np.array(points)], colors=[(255, 0, 255)],
                            radii=0.002)
        else:
            recorder.clear("world/primitive/path")
        target = target_point(plan.target)
        if target is not None:
            recorder.points("world/primitive/target", target[None, :], colors=[(255, 0, 255)],
                            radii=0.008, labels=[f"{self.slot} target"])
        else:
            recorder.clear("world/primitive/target")
