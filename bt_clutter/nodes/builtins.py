"""Every py_trees composite, decorator, behaviour and idiom, registered for tree files.

Each entry builds the py_trees class itself, so tree files get plain py_trees
semantics (``tests/bt_clutter/test_parity.py`` checks them tick for tick
against hand-built trees, and ``test_py_trees_coverage.py`` fails when a public
py_trees class or idiom has no YAML name). Entries are generated from the
classes where the constructor needs nothing but a name (``success``,
``dummy``) or a name and a child (``inverter``, ``count``); the others have a
small adapter that turns YAML values into what py_trees wants (statuses,
comparison expressions, policies). Status parameters take ``success`` /
``failure`` / ``running`` / ``invalid``.

Deliberate differences, each under a name of its own:

* ``timeout`` and ``wait`` (:mod:`bt_clutter.nodes.flow`) count simulated time;
  py_trees' wall-clock ``Timeout`` and ``Timer`` are ``wall_timeout`` and
  ``wall_timer`` (never deterministic);
* ``for_each`` (flow) does not tick its child for an empty list; py_trees'
  ``ForEach`` is ``py_trees_for_each``;
* ``eternal_guard`` takes its condition as a subtree (py_trees' ``EternalGuard``
  class wants a Python callable, which a file cannot give) and otherwise ticks as
  that class does: a RUNNING condition passes, like SUCCESS;
* ``probabilistic_behaviour`` draws from its own stream of the run's seed
  (:mod:`bt_clutter.seeds`), not from the process-global ``random``.

Every builder records the py_trees class (or idiom) it stands for in ``wraps``.
"""

from __future__ import annotations

import inspect
import operator
import re
from collections.abc import Callable
from typing import Any

import py_trees
import py_trees.timers
from py_trees.common import ComparisonExpression, OneShotPolicy, ParallelPolicy, Status

from bt_clutter.params import NodeRef, Param, ParamError
from bt_clutter.registry import register_node
from bt_clutter.yamlsrc import did_you_mean

STATUS_NAMES = ("success", "failure", "running", "invalid")
def is_in(current: Any, values: Any) -> bool:
    """``op: in``: the key's value is one of ``values`` (a list in the tree file)."""
    return current in values


def is_not_in(current: Any, values: Any) -> bool:
    return current not in values


OPERATORS: dict[str, Callable[[Any, Any], Any]] = {
    "==": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
    "in": is_in,
    "not in": is_not_in,
}
LOGIC = {"and": operator.and_, "or": operator.or_, "xor": operator.xor}
ONE_SHOT_POLICIES = {"on_completion": OneShotPolicy.ON_COMPLETION,
                     "on_successful_completion": OneShotPolicy.ON_SUCCESSFUL_COMPLETION}


def status(name: str | None) -> Status | None:
    return None if name is None else Status[name.upper()]


def snake_case(name: str) -> str:
    """``SuccessIsFailure`` -> ``success_is_failure``."""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def wraps(*wrapped: Any) -> Callable[[Any], Any]:
    """Record which py_trees classes or idioms a builder stands for."""

    def mark(target: Any) -> Any:
        target.wraps = wrapped
        return target

    return mark


def _init_params(cls: type) -> list[str]:
    return list(inspect.signature(cls).parameters)


def _public_classes(module: Any, base: type) -> list[type]:
    return [cls for _, cls in inspect.getmembers(module, inspect.isclass)
            if cls.__module__ == module.__name__ and issubclass(cls, base) and cls is not base]


# ------------------------------------------------------------------ composites


def _composite(name: str, cls: type, doc: str) -> None:
    @register_node(name, arity="composite", doc=doc,
                   params={"memory": Param(bool, True, "resume the running child next tick "
                                           "instead of restarting from the first")})
    @wraps(cls)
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
        "selected": Param(list, None, "names of the children that must succeed "
                          "(policy success_on_selected)", nullable=True),
    },
    doc="Tick all children every tick (py_trees Parallel with its policies).",
)
@wraps(py_trees.composites.Parallel)
def _parallel(name: str, ctx: Any, children: list, policy: str = "success_on_all",
              synchronise: bool = True, selected: list | None = None) -> py_trees.behaviour.Behaviour:
    if policy == "success_on_all":
        pol: ParallelPolicy.Base = ParallelPolicy.SuccessOnAll(synchronise=synchronise)
    elif policy == "success_on_one":
        pol = ParallelPolicy.SuccessOnOne()
    else:
        pol = ParallelPolicy.SuccessOnSelected(children=_selected(children, selected),
                                               synchronise=synchronise)
    if selected is not None and policy != "success_on_selected":
        raise ParamError("selected", "'selected' only applies to policy success_on_selected")
    parallel = py_trees.composites.Parallel(name=name, policy=pol, children=children)
    try:  # what py_trees would otherwise only find in setup(), after the run started
        parallel.validate_policy_configuration()
    except RuntimeError as exc:
        raise ParamError("policy", str(exc)) from None
    return parallel


def _selected(children: list, selected: list | None) -> list:
    names = [c.name for c in children]
    if not selected:
        raise ParamError("selected", "policy success_on_selected needs 'selected': the names "
                         f"of the children that must succeed (children: {', '.join(names)})")
    for index, wanted in enumerate(selected):
        if wanted not in names:
            raise ParamError("selected", f"no child named {wanted!r}"
                             f"{did_you_mean(str(wanted), names)}; children: {', '.join(names)}",
                             index=index)
    return [c for c in children if c.name in selected]


# ------------------------------------------------------------------ decorators

_DECORATOR_DOCS = {
    "Inverter": "SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING stays.",
    "PassThrough": "The child's status, unchanged.",
    "Count": "The child's status, unchanged; counts the child's ticks and statuses.",
}


def _plain_decorator(cls: type) -> None:
    """A decorator whose constructor takes only a name and a child."""
    match = re.fullmatch(r"([A-Z][a-z]+)Is([A-Z][a-z]+)", cls.__name__)
    doc = (f"The child's {match[1].upper()} becomes {match[2].upper()}; other statuses pass "
           "through" if match else _DECORATOR_DOCS.get(cls.__name__, cls.__name__))
    doc = f"{doc.rstrip('.')} (py_trees {cls.__name__})."

    @register_node(snake_case(cls.__name__), arity="decorator", doc=doc)
    @wraps(cls)
    def build(name: str, ctx: Any, child: Any) -> py_trees.behaviour.Behaviour:
        return cls(name=name, child=child)


for _cls in _public_classes(py_trees.decorators, py_trees.decorators.Decorator):
    if _init_params(_cls) == ["name", "child"]:
        _plain_decorator(_cls)


@register_node("retry", arity="decorator",
               params={"attempts": Param(int, 3, "failures tolerated before FAILURE", minimum=1)},
               doc="Re-run the child after a failure, up to `attempts` failures (py_trees Retry).")
@wraps(py_trees.decorators.Retry)
def _retry(name: str, ctx: Any, child: Any, attempts: int = 3) -> py_trees.behaviour.Behaviour:
    return py_trees.decorators.Retry(name=name, child=child, num_failures=attempts)


@register_node("repeat", arity="decorator",
               params={"successes": Param(int, -1, "successes needed (-1: forever)")},
               doc="Re-run the child after each success (py_trees Repeat); FAILURE on a failure.")
@wraps(py_trees.decorators.Repeat)
def _repeat(name: str, ctx: Any, child: Any, successes: int = -1) -> py_trees.behaviour.Behaviour:
    return py_trees.decorators.Repeat(name=name, child=child, num_success=successes)


@register_node("one_shot", arity="decorator",
               params={"policy": Param(str, "on_completion", choices=tuple(ONE_SHOT_POLICIES))},
               doc="Run the child until it completes once, then keep returning that (py_trees OneShot).")
@wraps(py_trees.decorators.OneShot)
def _one_shot(name: str, ctx: Any, child: Any, policy: str = "on_completion") -> Any:
    return py_trees.decorators.OneShot(name=name, child=child, policy=ONE_SHOT_POLICIES[policy])


@register_node("status_condition", arity="decorator",
               params={"status": Param(str, "success", choices=STATUS_NAMES)},
               doc="RUNNING until the child returns `status`, then SUCCESS (py_trees Condition).")
@wraps(py_trees.decorators.Condition)
def _condition_deco(name: str, ctx: Any, child: Any, status: str = "success") -> Any:
    return py_trees.decorators.Condition(name=name, child=child, status=Status[status.upper()])


class SubtreeEternalGuard(py_trees.decorators.EternalGuard):
    """py_trees' ``EternalGuard`` whose condition is a subtree, ticked before the child on
    every tick: FAILURE stops the child and fails the guard; SUCCESS *or RUNNING* lets
    the child tick, as py_trees' class treats a callable's statuses. The condition is
    the guard's first child in ``children`` (drawn, recorded, set up and stopped like
    any node); ``decorated`` is the guarded child."""

    def __init__(self, name: str, child: Any, condition: Any) -> None:
        self.condition_node = condition
        super().__init__(name=name, child=child, condition=self._condition_status)
        condition.parent = self
        self.children.insert(0, condition)

    def _condition_status(self) -> Status:
        return self.condition_node.status

    def tick(self) -> Any:
        yield from self.condition_node.tick()
        yield from super().tick()  # reads the status the condition just returned

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if self.condition_node.status == Status.RUNNING or (
                new_status == Status.INVALID and self.condition_node.status != Status.INVALID):
            self.condition_node.stop(Status.INVALID)
        super().stop(new_status)


@register_node("eternal_guard", arity="decorator",
               params={"condition": Param(NodeRef, doc="a node (subtree) ticked before the child "
                                          "on every tick")},
               doc="Tick `condition` before the child on every tick: FAILURE stops the running "
                   "child and fails the guard, SUCCESS or RUNNING ticks the child (py_trees "
                   "EternalGuard, with a subtree as its condition).")
@wraps(py_trees.decorators.EternalGuard)
def _eternal_guard(name: str, ctx: Any, child: Any, condition: Any) -> Any:
    return SubtreeEternalGuard(name=name, child=child, condition=condition)


@register_node("status_to_blackboard", arity="decorator",
               params={"key": Param(str, doc="blackboard key receiving the child's status")},
               writes=("$key",),
               doc="Write the child's status to a blackboard key (py_trees StatusToBlackboard).")
@wraps(py_trees.decorators.StatusToBlackboard)
def _status_to_bb(name: str, ctx: Any, child: Any, key: str) -> Any:
    return py_trees.decorators.StatusToBlackboard(name=name, child=child, variable_name=ctx.key(key))


@register_node("wall_timeout", arity="decorator",
               params={"seconds": Param(float, 5.0, minimum=0.0)},
               doc="py_trees Timeout on the WALL clock; not deterministic, prefer `timeout`.")
@wraps(py_trees.decorators.Timeout)
def _wall_timeout(name: str, ctx: Any, child: Any, seconds: float = 5.0) -> Any:
    return py_trees.decorators.Timeout(name=name, child=child, duration=seconds)


# The parameters of both for-each decorators (``py_trees_for_each`` and ``flow.for_each``).
FOR_EACH_PARAMS = {"items": Param(str, doc="blackboard key holding a list"),
                   "as": Param(str, doc="blackboard key set to the current item")}


@register_node("py_trees_for_each", arity="decorator", params=FOR_EACH_PARAMS,
               reads=("$items",), writes=("$as",),
               doc="py_trees ForEach: like `for_each`, but an empty list still ticks the child "
                   "once (with no item set) and a null item ends the loop.")
@wraps(py_trees.decorators.ForEach)
def _py_trees_for_each(name: str, ctx: Any, child: Any, items: str, **params: Any) -> Any:
    return py_trees.decorators.ForEach(name=name, child=child, source_key=ctx.key(items),
                                       target_key=ctx.key(params["as"]))


# ------------------------------------------------------------------ behaviours


def _plain_behaviour(cls: type) -> None:
    """A behaviour whose constructor takes only a name: documented by what it returns."""
    probe = cls(name="probe")
    probe.tick_once()
    returned = probe.status.value

    @register_node(snake_case(cls.__name__), doc=f"{returned} on every tick (py_trees {cls.__name__}).")
    @wraps(cls)
    def build(name: str, ctx: Any) -> py_trees.behaviour.Behaviour:
        return cls(name=name)


for _cls in _public_classes(py_trees.behaviours, py_trees.behaviour.Behaviour):
    if _init_params(_cls) == ["name"]:
        _plain_behaviour(_cls)


@register_node("status_queue",
               params={"queue": Param(list, doc="statuses returned one per tick",
                                      item_choices=STATUS_NAMES),
                       "eventually": Param(str, None, "status once the queue is empty",
                                           choices=STATUS_NAMES)},
               doc="Return the statuses of `queue` one per tick, then `eventually` (py_trees StatusQueue).")
@wraps(py_trees.behaviours.StatusQueue)
def _status_queue(name: str, ctx: Any, queue: list, eventually: str | None = None) -> Any:
    return py_trees.behaviours.StatusQueue(
        name=name, queue=[Status[str(s).upper()] for s in queue], eventually=status(eventually)
    )


@register_node("tick_counter",
               params={"duration": Param(int, 5, "ticks spent RUNNING", minimum=0),
                       "completion_status": Param(str, "success", choices=STATUS_NAMES)},
               doc="RUNNING for `duration` ticks, then `completion_status` (py_trees TickCounter).")
@wraps(py_trees.behaviours.TickCounter)
def _tick_counter(name: str, ctx: Any, duration: int = 5, completion_status: str = "success") -> Any:
    return py_trees.behaviours.TickCounter(name=name, duration=duration,
                                           completion_status=Status[completion_status.upper()])


@register_node("periodic", params={"n": Param(int, 2, minimum=1)},
               doc="Cycle RUNNING/SUCCESS/FAILURE every `n` ticks (py_trees Periodic).")
@wraps(py_trees.behaviours.Periodic)
def _periodic(name: str, ctx: Any, n: int = 2) -> Any:
    return py_trees.behaviours.Periodic(name=name, n=n)


@register_node("success_every_n", params={"n": Param(int, 2, minimum=1)},
               doc="SUCCESS every `n`th tick, else FAILURE (py_trees SuccessEveryN).")
@wraps(py_trees.behaviours.SuccessEveryN)
def _success_every_n(name: str, ctx: Any, n: int = 2) -> Any:
    return py_trees.behaviours.SuccessEveryN(name=name, n=n)


class SeededProbabilistic(py_trees.behaviours.ProbabilisticBehaviour):
    """py_trees' ProbabilisticBehaviour drawing from its own stream of the run's seed
    (py_trees draws from the process-global ``random``, which no seed fixes)."""

    def __init__(self, name: str, ctx: Any, weights: list[float]) -> None:
        super().__init__(name=name, weights=list(weights))
        self.ctx = ctx
        total = float(sum(weights))
        self.probabilities = [w / total for w in weights]

    def update(self) -> Status:
        return self._population[int(self.ctx.node_rng(self).choice(3, p=self.probabilities))]


@register_node("probabilistic_behaviour",
               params={"weights": Param(list, [1.0, 1.0, 1.0],
                                        "relative weights of SUCCESS, FAILURE, RUNNING")},
               doc="SUCCESS, FAILURE or RUNNING at random by `weights`, from the run's seed "
                   "(py_trees ProbabilisticBehaviour).")
@wraps(py_trees.behaviours.ProbabilisticBehaviour)
def _probabilistic(name: str, ctx: Any, weights: list | None = None) -> Any:
    weights = [1.0, 1.0, 1.0] if weights is None else weights
    if len(weights) != 3 or not all(isinstance(w, int | float) and not isinstance(w, bool)
                                    and w >= 0 for w in weights) or sum(weights) <= 0:
        raise ParamError("weights", "expected three non-negative numbers (SUCCESS, FAILURE, "
                         f"RUNNING) that are not all zero, got {weights!r}")
    return SeededProbabilistic(name, ctx, [float(w) for w in weights])


@register_node("set_blackboard_variable",
               params={"key": Param(str), "value": Param(object, None),
                       "overwrite": Param(bool, True)},
               writes=("$key",),
               doc="Write `value` to blackboard `key` (py_trees SetBlackboardVariable).")
@wraps(py_trees.behaviours.SetBlackboardVariable)
def _set_bb(name: str, ctx: Any, key: str, value: Any = None, overwrite: bool = True) -> Any:
    return py_trees.behaviours.SetBlackboardVariable(
        name=name, variable_name=ctx.key(key), variable_value=value, overwrite=overwrite)


@register_node("unset_blackboard_variable", params={"key": Param(str)}, writes=("$key",),
               doc="Remove blackboard `key` (py_trees UnsetBlackboardVariable).")
@wraps(py_trees.behaviours.UnsetBlackboardVariable)
def _unset_bb(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.UnsetBlackboardVariable(name=name, key=ctx.key(key))


@register_node("check_blackboard_variable_exists", params={"key": Param(str)}, reads=("$key",),
               doc="SUCCESS when blackboard `key` is set (py_trees CheckBlackboardVariableExists).")
@wraps(py_trees.behaviours.CheckBlackboardVariableExists)
def _check_exists(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.CheckBlackboardVariableExists(name=name, variable_name=ctx.key(key))


@register_node("wait_for_blackboard_variable", params={"key": Param(str)}, reads=("$key",),
               doc="RUNNING until blackboard `key` is set (py_trees WaitForBlackboardVariable).")
@wraps(py_trees.behaviours.WaitForBlackboardVariable)
def _wait_for(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.WaitForBlackboardVariable(name=name, variable_name=ctx.key(key))


_COMPARE = {"key": Param(str, doc="blackboard key"),
            "operator": Param(str, "==", choices=tuple(OPERATORS)),
            "value": Param(object, None, "compared with the key's value")}


def _expression(ctx: Any, key: str, op: str, value: Any) -> ComparisonExpression:
    return ComparisonExpression(variable=ctx.key(key), value=value, operator=OPERATORS[op])


def _comparison_behaviour(node: str, cls: type, doc: str) -> None:
    """A py_trees behaviour built from one comparison of a blackboard key (``_COMPARE``)."""

    @register_node(node, params=_COMPARE, reads=("$key",), doc=doc)
    @wraps(cls)
    def build(name: str, ctx: Any, key: str, operator: str = "==", value: Any = None) -> Any:
        return cls(name=name, check=_expression(ctx, key, operator, value))


_comparison_behaviour("check_blackboard_variable_value",
                      py_trees.behaviours.CheckBlackboardVariableValue,
                      "SUCCESS when blackboard `key` compares true with `value`, else FAILURE "
                      "(py_trees CheckBlackboardVariableValue).")
_comparison_behaviour("wait_for_blackboard_variable_value",
                      py_trees.behaviours.WaitForBlackboardVariableValue,
                      "RUNNING until blackboard `key` compares true with `value`, then SUCCESS "
                      "(py_trees WaitForBlackboardVariableValue).")


def expressions(ctx: Any, param: str, checks: Any) -> list[ComparisonExpression]:
    """``[{key, operator, value}, ...]`` -> py_trees comparison expressions."""
    out = []
    for index, check in enumerate(checks):
        if not isinstance(check, dict) or not isinstance(check.get("key"), str) \
                or set(check) - {"key", "operator", "value"}:
            raise ParamError(param, "each entry is a mapping {key: K, operator: OP, value: V}, "
                             f"got {check!r}", index=index)
        op = check.get("operator", "==")
        if op not in OPERATORS:
            raise ParamError(param, f"operator {op!r} is not one of {', '.join(OPERATORS)}",
                             index=index)
        out.append(_expression(ctx, check["key"], op, check.get("value")))
    return out


@register_node("check_blackboard_variable_values",
               params={"checks": Param(list, doc="comparisons [{key, operator, value}, ...]"),
                       "logic": Param(str, "and", "how the results combine", choices=tuple(LOGIC)),
                       "namespace": Param(str, None, "blackboard key under which each "
                                          "comparison's result is written (as 1, 2, ...)")},
               reads=("$checks[].key",), writes=("$namespace/#checks",),
               doc="Combine several blackboard comparisons with and/or/xor "
                   "(py_trees CheckBlackboardVariableValues).")
@wraps(py_trees.behaviours.CheckBlackboardVariableValues)
def _check_values(name: str, ctx: Any, checks: list, logic: str = "and",
                  namespace: str | None = None) -> Any:
    return py_trees.behaviours.CheckBlackboardVariableValues(
        name=name, checks=expressions(ctx, "checks", checks), operator=LOGIC[logic],
        namespace=ctx.key(namespace) if namespace else None)


@register_node("compare_blackboard_variables",
               params={"key1": Param(str), "key2": Param(str),
                       "operator": Param(str, "==", choices=tuple(OPERATORS))},
               reads=("$key1", "$key2"),
               doc="SUCCESS when blackboard `key1` compares true with `key2` "
                   "(py_trees CompareBlackboardVariables).")
@wraps(py_trees.behaviours.CompareBlackboardVariables)
def _compare(name: str, ctx: Any, key1: str, key2: str, operator: str = "==") -> Any:
    return py_trees.behaviours.CompareBlackboardVariables(
        name=name, var1_key=ctx.key(key1), var2_key=ctx.key(key2), operator=OPERATORS[operator])


@register_node("blackboard_to_status", params={"key": Param(str)}, reads=("$key",),
               doc="Return the status stored in blackboard `key` (py_trees BlackboardToStatus).")
@wraps(py_trees.behaviours.BlackboardToStatus)
def _bb_to_status(name: str, ctx: Any, key: str) -> Any:
    return py_trees.behaviours.BlackboardToStatus(name=name, variable_name=ctx.key(key))


@register_node("wall_timer", params={"seconds": Param(float, 5.0, minimum=0.0)},
               doc="py_trees Timer on the WALL clock; not deterministic, prefer `wait`.")
@wraps(py_trees.timers.Timer)
def _wall_timer(name: str, ctx: Any, seconds: float = 5.0) -> Any:
    return py_trees.timers.Timer(name=name, duration=seconds)


# ------------------------------------------------------------------ idioms


@register_node("either_or", arity="composite",
               params={"conditions": Param(list, doc="one comparison {key, operator, value} per "
                                           "child; exactly one must hold"),
                       "namespace": Param(str, None, "blackboard key for the idiom's own variables")},
               reads=("$conditions[].key",), writes=("$namespace/#conditions",),
               doc="Run the one child whose condition holds, first come first served, to "
                   "completion (py_trees idiom either_or).")
@wraps(py_trees.idioms.either_or)
def _either_or(name: str, ctx: Any, children: list, conditions: list,
               namespace: str | None = None) -> Any:
    if len(conditions) != len(children):
        raise ParamError("conditions", f"needs one condition per child: {len(conditions)} "
                         f"conditions, {len(children)} children")
    return py_trees.idioms.either_or(conditions=expressions(ctx, "conditions", conditions),
                                     subtrees=children, name=name,
                                     namespace=ctx.key(namespace) if namespace else None)


@register_node("oneshot", arity="decorator",
               params={"key": Param(str, "oneshot", "blackboard key remembering the outcome"),
                       "policy": Param(str, "on_successful_completion",
                                       choices=tuple(ONE_SHOT_POLICIES))},
               writes=("$key",),
               doc="Run the child to completion once, remembered on the blackboard, then "
                   "return that outcome (py_trees idiom oneshot; see also `one_shot`).")
@wraps(py_trees.idioms.oneshot)
def _oneshot(name: str, ctx: Any, child: Any, key: str = "oneshot",
             policy: str = "on_successful_completion") -> Any:
    return py_trees.idioms.oneshot(behaviour=child, name=name, variable_name=ctx.key(key),
                                   policy=ONE_SHOT_POLICIES[policy])


@register_node("pick_up_where_you_left_off", arity="composite", writes=("/{child}_done",),
               doc="A sequence of tasks that, after an interruption, resumes at the first task "
                   "not yet done (py_trees idiom pick_up_where_you_left_off).")
@wraps(py_trees.idioms.pick_up_where_you_left_off)
def _pick_up(name: str, ctx: Any, children: list) -> Any:
    return py_trees.idioms.pick_up_where_you_left_off(name=name, tasks=children)
