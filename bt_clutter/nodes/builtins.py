"""py_trees' own composites, decorators and behaviours, registered for tree files.

Each entry wraps the py_trees class directly, so tree files get plain py_trees
semantics (and the tests check tick-for-tick parity with hand-built trees).
Status parameters take ``success`` / ``failure`` / ``running`` / ``invalid``.
The one deliberate exception is ``timeout``: py_trees' ``Timeout`` reads the
wall clock, so :mod:`bt_clutter.nodes.flow` provides one on the simulated
clock under that name; py_trees' own is available as ``wall_timeout`` for
completeness but is never deterministic.
"""

from __future__ import annotations

import operator
from typing import Any

import py_trees
from py_trees.common import ComparisonExpression, OneShotPolicy, ParallelPolicy, Status

from bt_clutter.params import NodeRef, Param
from bt_clutter.registry import register_node

STATUS_NAMES = ("success", "failure", "running", "invalid")
OPERATORS = {
    "==": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


def status(name: str | None) -> Status | None:
    return None if name is None else Status[name.upper()]


def _composite(name: str, cls: type, doc: str) -> None:
    @register_node(name, arity="composite", doc=doc,
                   params={"memory": Param(bool, True, "resume the running child next tick "
                                           "instead of restarting from the first")})
    def build(name: str, ctx: Any, children: list, memory: bool = True) -> py_trees.behaviour.Behaviour:
        return cls(name=name, memory=memory, children=children)


_composite("sequence", py_trees.composites.Sequence,
           "Tick children in order; FAILURE at the first child that fails (py_trees Sequence).")
_composite("selector", py_trees.composites.Selector,
           "Tick children in order; SUCCESS at the first child that succeeds (py_trees Selector).")


@register_node(
    "parallel",
    arity="composite",
    params={
        "policy": Param(str, "success_on_all", "when the parallel succeeds",
                        choices=("success_on_all", "success_on_one", "success_on_selected")),
        "synchronise": Param(bool, True, "succeeded children are not re-ticked"),
        "selected": Param(list, None, "child names for success_on_selected", nullable=True),
    },
    doc="Tick all children every tick (py_trees Parallel with its policies).",
)
def _parallel(name: str, ctx: Any, children: list, policy: str = "success_on_all",
              synchronise: bool = True, selected: list | None = None) -> py_trees.behaviour.Behaviour:
    if policy == "success_on_all":
        pol: ParallelPolicy.Base = ParallelPolicy.SuccessOnAll(synchronise=synchronise)
    elif policy == "success_on_one":
        pol = ParallelPolicy.SuccessOnOne()
    else:
        chosen = [c for c in children if c.name in (selected or [])]
        pol = ParallelPolicy.SuccessOnSelected(children=chosen, synchronise=synchronise)
    return py_trees.composites.Parallel(name=name, policy=pol, children=children)


def _decorator(name: str, cls: type, doc: str) -> None:
    @register_node(name, arity="decorator", doc=doc)
    def build(name: str, ctx: Any, child: Any) -> py_trees.behaviour.Behaviour:
        return cls(name=name, child=child)


for _name, _cls in {
    "inverter": py_trees.decorators.Inverter,
    "success_is_failure": py_trees.decorators.SuccessIsFailure,
    "failure_is_success": py_trees.decorators.FailureIsSuccess,
    "failure_is_running": py_trees.decorators.FailureIsRunning,
    "running_is_failure": py_trees.decorators.RunningIsFailure,
    "running_is_success": py_trees.decorators.RunningIsSuccess,
    "success_is_running": py_trees.decorators.SuccessIsRunning,
    "pass_through": py_trees.decorators.PassThrough,
}.items():
    _decorator(_name, _cls, f"py_trees {_cls.__name__}: {(_cls.__doc__ or '').strip().splitlines()[0]}")


@register_node("retry", arity="decorator",
               params={"attempts": Param(int, 3, "failures tolerated before FAILURE")},
               doc="Re-run the child after a failure, up to `attempts` failures (py_trees Retry).")
def _retry(name: str, ctx: Any, child: Any, attempts: int = 3) -> py_trees.behaviour.Behaviour:
    return py_trees.decorators.Retry(name=name, child=child, num_failures=attempts)


@register_node("repeat", arity="decorator",
               params={"successes": Param(int, -1, "successes needed (-1: forever)")},
               doc="Re-run the child after each success (py_trees Repeat); FAILURE on a failure.")
def _repeat(name: str, ctx: Any, child: Any, successes: int = -1) -> py_trees.behaviour.Behaviour:
    return py_trees.decorators.Repeat(name=name, child=child, num_success=successes)


@register_node("one_shot", arity="decorator",
               params={"policy": Param(str, "on_completion", choices=("on_completion",
                                                                       "on_successful_completion"))},
               doc="Run the child until it completes once, then keep returning that (py_trees OneShot).")
def _one_shot(name: str, ctx: Any, child: Any, policy: str = "on_completion") -> Any:
    pol = (OneShotPolicy.ON_COMPLETION if policy == "on_completion"
           else OneShotPolicy.ON_SUCCESSFUL_COMPLETION)
    return py_trees.decorators.OneShot(name=name, child=child, policy=pol)


@register_node("status_condition", arity="decorator",
               params={"status": Param(str, "success", choices=STATUS_NAMES)},
               doc="RUNNING until the child returns `status`, then SUCCESS (py_trees Condition).")
def _condition_deco(name: str, ctx: Any, child: Any, status: str = "success") -> Any:
    return py_trees.decorators.Condition(name=name, child=child, status=Status[status.upper()])


@register_node("eternal_guard", arity="decorator",
               params={"condition": Param(NodeRef, doc="a node; checked every tick before the child")},
               doc="Tick the child only while the guard condition node succeeds (py_trees EternalGuard).")
def _eternal_guard(name: str, ctx: Any, child: Any, condition: Any) -> Any:
    return py_trees.decorators.EternalGuard(name=name, child=child, condition=condition)


@register_node("status_to_blackboard", arity="decorator",
               params={"key": Param(str, doc="blackboard key receiving the child's status")},
               writes=("$key",),
               doc="Write the child's status to a blackboard key (py_trees StatusToBlackboard).")
def _status_to_bb(name: str, ctx: Any, child: Any, key: str) -> Any:
    return py_trees.decorators.StatusToBlackboard(name=name, child=child, variable_name=ctx.key(key))


@register_node("wall_timeout", arity="decorator",
               params={"seconds": Param(float, 5.0)},
               doc="py_trees Timeout on the WALL clock; not deterministic, prefer `timeout`.")
def _wall_timeout(name: str, ctx: Any, child: Any, seconds: float = 5.0) -> Any:
    return py_trees.decorators.Timeout(name=name, child=child, duration=seconds)


def _leaf(name: str, cls: type) -> None:
    @register_node(name, doc=f"py_trees {cls.__name__}: always {name.upper()}.")
    def build(name: str, ctx: Any) -> py_trees.behaviour.Behaviour:
        return cls(name=name)


_leaf("success", py_trees.behaviours.Success)
_leaf("failure", py_trees.behaviours.Failure)
_leaf("running", py_trees.behaviours.Running)


@register_node("dummy", doc="py_trees Dummy: crash-test dummy, always SUCCESS.")
def _dummy(name: str, ctx: Any) -> Any:
    return py_trees.behaviours.Dummy(name=name)


@register_node("status_queue",
               params={"queue": Param(list, doc="statuses returned one per tick"),
                       "eventually": Param(str, None, "status once the queue is empty",
                                           choices=STATUS_NAMES)},
               doc="Return the statuses of `queue` one per tick, then `eventually` (py_trees StatusQueue).")
def _status_queue(name: str, ctx: Any, queue: list, eventually: str | None = None) -> Any:
    return py_trees.behaviours.StatusQueue(
        name=name, queue=[Status[str(s).upper()] for s in queue], eventually=status(eventually)
    )


@register_node("tick_counter",
               params={"duration": Param(int, 5, "ticks spent RUNNING"),
                       "completion_status": Param(str, "success", choices=STATUS_NAMES)},
               doc="RUNNING for `duration` ticks, then `completion_status` (py_trees TickCounter).")
def _tick_counter(name: str, ctx: Any, duration: int = 5, completion_status: str = "success") -> Any:
    return py_trees.behaviours.TickCounter(name=name, duration=duration,
                                           completion_status=Status[completion_status.upper()])


@register_node("periodic", params={"n": Param(int, 2)},
               doc="Cycle RUNNING/SUCCESS/FAILURE every `n` ticks (py_trees Periodic).")
def _periodic(name: str, ctx: Any, n: int = 2) -> Any:
    return py_trees.behaviours.Periodic(name=name, n=n)


@register_node("success_every_n", params={"n": Param(int, 2)},
               doc="SUCCESS every `n`th tick, else FAILURE (py_trees SuccessEveryN).")
def _success_every_n(name: str, ctx: Any, n: int = 2) -> Any:
    return py_trees.behaviours.SuccessEveryN(name=name, n=n)


@register_node("set_blackboard_variable",
               params={"key": Param(str), "value": Param(object, None),
                       "overwrite": Param(bool, True)},
               writes=("$key",),
               doc="Write `value` to blackboard `key` (py_trees SetBlackboardVariable).")
def _set_bb(name: str, ctx: Any, key: str, value: Any = None, overwrite: bool = True) -> Any:
    return py_trees.behaviours.SetBlackboardVariable(
        name=name, variable_name=ctx.key(key), variable_value=value, overwrite=overwrite)


@register_node("unset_blackboard_variable", params={"key": Param(str)}, writes=("$key",),
               doc="Remove blackboard `key` (py_trees UnsetBlackboardVariable).")
def _unset_bb(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.UnsetBlackboardVariable(name=name, key=ctx.key(key))


@register_node("check_blackboard_variable_exists", params={"key": Param(str)}, reads=("$key",),
               doc="SUCCESS when blackboard `key` is set (py_trees CheckBlackboardVariableExists).")
def _check_exists(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.CheckBlackboardVariableExists(name=name, variable_name=ctx.key(key))


@register_node("wait_for_blackboard_variable", params={"key": Param(str)}, reads=("$key",),
               doc="RUNNING until blackboard `key` is set (py_trees WaitForBlackboardVariable).")
def _wait_for(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.WaitForBlackboardVariable(name=name, variable_name=ctx.key(key))


@register_node("check_blackboard_variable_value",
               params={"key": Param(str), "operator": Param(str, "==", choices=tuple(OPERATORS)),
                       "value": Param(object, None)},
               reads=("$key",),
               doc="Compare blackboard `key` with `value` (py_trees CheckBlackboardVariableValue).")
def _check_value(name: str, ctx: Any, key: str, operator: str = "==", value: Any = None) -> Any:
    check = ComparisonExpression(variable=ctx.key(key), value=value, operator=OPERATORS[operator])
    return py_trees.behaviours.CheckBlackboardVariableValue(name=name, check=check)


@register_node("blackboard_to_status", params={"key": Param(str)}, reads=("$key",),
               doc="Return the status stored in blackboard `key` (py_trees BlackboardToStatus).")
def _bb_to_status(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.BlackboardToStatus(name=name, variable_name=ctx.key(key))
