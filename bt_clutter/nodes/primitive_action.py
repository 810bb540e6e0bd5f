"""``primitive``: the one behaviour that runs any manipulation primitive.

    - primitive: {slot: tumble, target: region, axis: x}

``initialise`` plans on the belief (pure), ``update`` advances the execution
generator one step per tick (RUNNING), ``terminate`` closes the generator and
halts the robot when the tree pre-empts the primitive. A
:class:`~bt_clutter.primitive.PrimitiveFailure` becomes FAILURE with its
reason as the feedback message, written to ``last_failure`` for the tree to
branch on and counted per slot for the run's metrics.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from py_trees.common import Status

from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.primitive import PrimitiveFailure
from bt_clutter.registry import register_node


@register_node(
    "primitive",
    params={
        "slot": Param(str, doc="primitive slot bound in the tree's `primitives:` section"),
        "target": Param(str, None, "blackboard key holding the target (null: the primitive picks)"),
        "belief": Param(str, "belief", "blackboard key holding the belief"),
    },
    reads=("$belief?", "$target"),
    writes=("last_outcome", "last_failure"),
    open_params=True,
    doc="Plan and execute the primitive bound to `slot`; other params go to its plan().",
)
class PrimitiveAction(Node):
    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        self.slot: str = params["slot"]
        self.options = {k: v for k, v in params.items() if k not in ("slot", "target", "belief")}
        self._execution: Iterator[None] | None = None
        self._failure: PrimitiveFailure | None = None

    @staticmethod
    def display_name(params: dict[str, Any]) -> str:
        """Default node name: the slot and its options, e.g. ``tumble(axis=x)``."""
        options = ", ".join(f"{k}={v}" for k, v in params.items()
                            if k not in ("slot", "target", "belief") and v is not None)
        return f"{params.get('slot')}({options})" if options else str(params.get("slot"))

    @property
    def primitive(self) -> Any:
        return self.ctx.primitives[self.slot]

    def _stats(self) -> dict[str, Any]:
        return self.ctx.run.primitive_stats.setdefault(
            self.slot, {"executions": 0, "successes": 0, "failures": {}, "plan_failures": 0}
        )

    def initialise(self) -> None:
        self._execution, self._failure = None, None
        stats = self._stats()
        try:
            belief = self.read(self.params.get("belief", "belief"), None)
            target_key = self.params.get("target")
            target = self.read(target_key, None) if target_key else None
            plan = self.primitive.plan(belief, target, **self.options)
            robot = self.ctx.world.robot if self.ctx.world is not None else None
            self._execution = iter(self.primitive.execute(robot, plan))
            stats["executions"] += 1  # counted once planning succeeded: a manipulation
        except PrimitiveFailure as failure:
            self._failure = failure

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
                return Status.SUCCESS
            except PrimitiveFailure as raised:
                self._failure = raised
        failure = self._failure or PrimitiveFailure("error", "primitive did not start")
        if self._execution is None:
            self._stats()["plan_failures"] += 1
        self._execution = None
        counts = self._stats()["failures"]
        counts[failure.reason.value] = counts.get(failure.reason.value, 0) + 1
        self.write("last_failure", failure.reason.value)
        return self.fail(str(failure))

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self._execution is not None:
            close = getattr(self._execution, "close", None)
            self._execution = None
            if callable(close):
                close()
            halt = getattr(self.primitive, "halt", None)
            if callable(halt) and self.ctx.world is not None:
                halt(self.ctx.world.robot)
