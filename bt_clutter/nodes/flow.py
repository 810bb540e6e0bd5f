"""Control flow on the simulated clock, plus blackboard conditions and loops.

* ``timeout`` / ``wait`` count simulated seconds (py_trees' Timeout counts
  wall-clock seconds, which would make runs non-deterministic);
* ``repeat_until`` loops a body until a condition holds, with an iteration cap
  so "no progress possible" ends the run instead of hanging;
* ``for_each`` runs its child once per item of a blackboard list.
"""

from __future__ import annotations

import operator
from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status

from bt_clutter.nodes.base import Node
from bt_clutter.nodes.builtins import FOR_EACH_PARAMS, OPERATORS
from bt_clutter.params import Param
from bt_clutter.registry import register_node

# Simulated time is a float sum of steps (20 x 0.05 s is 1.0000000000000002 s): a
# deadline counts as reached within this tolerance, so "1.0 s" means 1.0 s.
TIME_EPSILON = 1e-9


@register_node("timeout", arity="decorator",
               params={"seconds": Param(float, doc="simulated seconds before FAILURE",
                                        minimum=0.0)},
               doc="FAILURE (reason 'timeout') when the child runs longer than `seconds` of sim time.")
class SimTimeout(py_trees.decorators.Decorator):
    """py_trees' Timeout on the simulated clock: the child fails once it has run
    *longer* than ``seconds`` (py_trees compares ``now > finish_time`` too)."""

    def __init__(self, name: str, ctx: Any, child: Any, seconds: float) -> None:
        super().__init__(name=name, child=child)
        self.ctx = ctx
        self.seconds = seconds
        self._deadline = 0.0

    def initialise(self) -> None:
        self._deadline = self.ctx.clock.now + self.seconds

    def update(self) -> Status:
        overdue = self.ctx.clock.now > self._deadline + TIME_EPSILON
        if self.decorated.status == Status.RUNNING and overdue:
            self.decorated.stop(Status.INVALID)
            self.feedback_message = f"timeout: child ran over {self.seconds:g} s of sim time"
            return Status.FAILURE
        self.feedback_message = self.decorated.feedback_message
        return self.decorated.status


@register_node("wait", params={"seconds": Param(float, doc="simulated seconds to wait",
                                                minimum=0.0)},
               doc="RUNNING until `seconds` of simulated time have passed, then SUCCESS.")
class Wait(Node):
    def initialise(self) -> None:
        self._until = self.ctx.clock.now + float(self.params["seconds"])

    def update(self) -> Status:
        reached = self.ctx.clock.now >= self._until - TIME_EPSILON
        return Status.SUCCESS if reached else Status.RUNNING


def last_success(node: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour:
    """The last leaf that succeeded under ``node`` (what made a condition hold)."""
    while True:
        done = [c for c in getattr(node, "children", []) if c.status == Status.SUCCESS]
        if not done:
            return node
        node = done[-1]


@register_node("repeat_until", arity="composite",
               params={"max": Param(int, 1000, "iterations before giving up (FAILURE)")},
               doc="Tick `condition`; SUCCESS when it holds, else run `child` to completion and repeat.")
class RepeatUntil(py_trees.composites.Composite):
    """``repeat_until: {condition: NODE, child: NODE, max: N}``.

    py_trees has no loop-until-condition composite; building it from a
    Selector + Repeat would re-tick the body after the condition holds and
    cannot cap iterations, so it is written here. Children: [condition, body].
    A failing body ends the loop with FAILURE (wrap it in ``failure_is_success``
    to keep going).
    """

    child_keys = ("condition", "child")

    def __init__(self, name: str, ctx: Any, children: list, max: int = 1000) -> None:
        super().__init__(name=name, children=children)
        self.max_iterations = max
        self.iterations = 0
        self._in_body = False

    def initialise(self) -> None:
        self.iterations = 0
        self._in_body = False

    def failure_cause(self) -> py_trees.behaviour.Behaviour | None:
        """The failed body, or None when the loop gave up on its own (out of iterations):
        a failing condition only means "not yet"."""
        body = self.children[1]
        return body if body.status == Status.FAILURE else None

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        self.logger.debug(f"{self.__class__.__name__}.tick()")
        if self.status != Status.RUNNING:
            self.status = Status.INVALID
            self.initialise()
        condition, body = self.children
        if not self._in_body:
            for node in condition.tick():
                yield node
            if condition.status == Status.SUCCESS:
                self.current_child = condition
                self.feedback_message = (f"{last_success(condition).name} after "
                                         f"{self.iterations} iteration"
                                         f"{'' if self.iterations == 1 else 's'}")
                self.stop(Status.SUCCESS)
                yield self
                return
            if self.iterations >= self.max_iterations:
                self.feedback_message = f"no progress after {self.iterations} iterations"
                self.current_child = condition
                self.stop(Status.FAILURE)
                yield self
                return
            self._in_body = True
            self.iterations += 1
        for node in body.tick():
            yield node
        self.current_child = body
        if body.status == Status.RUNNING:
            self.status = Status.RUNNING
        elif body.status == Status.FAILURE:
            self.feedback_message = body.feedback_message
            self.stop(Status.FAILURE)
        else:
            self._in_body = False
            self.status = Status.RUNNING
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        for child in self.children:
            if child.status == Status.RUNNING:
                child.stop(Status.INVALID)
        self._in_body = False
        py_trees.behaviour.Behaviour.stop(self, new_status)


@register_node("for_each", arity="decorator", params=FOR_EACH_PARAMS,
               reads=("$items",), writes=("$as",),
               doc="Run the child once per item of a blackboard list; FAILURE when the child "
                   "fails; an empty list succeeds without ticking the child.")
class ForEach(py_trees.decorators.Decorator):
    """Like py_trees' ForEach (``py_trees_for_each``), with two differences: an empty
    list succeeds without ticking the child (py_trees ticks the child once with no
    item set, so it acts on a stale or missing item), and a ``None`` item is an
    item like any other (py_trees stops at it)."""

    def __init__(self, name: str, ctx: Any, child: Any, items: str, **params: Any) -> None:
        super().__init__(name=name, child=child)
        self.source = ctx.key(items)
        self.target = ctx.key(params["as"])
        self.bb = self.attach_blackboard_client(name=f"{name}-bb")
        self.bb.register_key(self.source, access=py_trees.common.Access.READ)
        self.bb.register_key(self.target, access=py_trees.common.Access.WRITE)
        self._items: list[Any] = []
        self._index = 0

    def initialise(self) -> None:
        try:
            value = self.bb.get(self.source)
        except KeyError:
            value = None
        self._items = list(value or [])
        self._index = 0
        if self._items:
            self.bb.set(self.target, self._items[0], overwrite=True)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        # py_trees' Decorator.tick, except that an empty list is not ticked into the child
        # (and initialise runs once: Decorator.tick would run it a second time).
        if self.status != Status.RUNNING:
            self.initialise()
        if not self._items:
            self.stop(Status.SUCCESS)
            yield self
            return
        yield from self.decorated.tick()
        new_status = self.update()
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:
        child_status = self.decorated.status
        if child_status == Status.SUCCESS:
            self._index += 1
            if self._index < len(self._items):
                self.bb.set(self.target, self._items[self._index], overwrite=True)
                return Status.RUNNING
            return Status.SUCCESS
        self.feedback_message = self.decorated.feedback_message
        return child_status


@register_node("condition",
               params={"key": Param(str, doc="blackboard key"),
                       "op": Param(str, "truthy", choices=(*OPERATORS, "truthy", "falsy")),
                       "value": Param(object, None, "compared with the key's value")},
               reads=("$key",),
               doc="SUCCESS when blackboard `key` compares true with `value` (or is truthy).")
class Condition(Node):
    def update(self) -> Status:
        try:
            current = self.read(self.params["key"])
        except KeyError as exc:
            return self.fail(str(exc))
        op = self.params.get("op", "truthy")
        if op == "truthy":
            ok = bool(current)
        elif op == "falsy":
            ok = not current
        else:
            try:
                value: Any = self.params.get("value")
                ok = bool(OPERATORS[op](current, value))
            except TypeError as exc:
                return self.fail(f"cannot compare: {exc}")
        return Status.SUCCESS if ok else self.fail(f"{self.params['key']} is {current!r}")


@register_node("set", params={"key": Param(str), "value": Param(object, None)},
               writes=("$key",), doc="Write `value` to blackboard `key`; SUCCESS.")
class SetValue(Node):
    def update(self) -> Status:
        self.write(self.params["key"], self.params.get("value"))
        return Status.SUCCESS


@register_node("increment",
               params={"key": Param(str), "by": Param(float, 1), "max": Param(float, None)},
               reads=("$key",), writes=("$key",),
               doc="Add `by` to numeric blackboard `key`; FAILURE when that would exceed `max`.")
class Increment(Node):
    def update(self) -> Status:
        key = self.params["key"]
        value = self.read(key, 0)
        new = operator.add(value, self.params.get("by", 1))
        if isinstance(value, int) and float(new).is_integer():
            new = int(new)
        limit = self.params.get("max")
        if limit is not None and new > limit:
            return self.fail(f"{key} would exceed {limit:g}")
        self.write(key, new)
        return Status.SUCCESS
