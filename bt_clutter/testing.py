"""Testing trees without a simulator: a clock-only world, a scripted primitive, and a
runner that returns what happened (docs/testing.md).

``world: clock`` gives a tree a simulated clock and nothing else, for trees of
pure logic and for tests. The ``testing.scripted`` primitive plays a script: a
fixed outcome (``steps`` ticks of ``dt`` simulated seconds, then success, or the
failure ``fail``), or one entry of ``outcomes`` per execution of its node, in
order, the last repeating::

    primitives: {grasp: testing.scripted}
    ... - primitive: {slot: grasp, outcomes: [empty_grasp, {status: failure,
                      reason: unreachable, duration: 2.0}, success]}

:func:`run` runs a tree (a file, a shipped tree's name, or YAML text) and returns a
:class:`TreeResult`: the summary, every node's status after each tick
(``result.statuses("grasp")``) and every primitive execution in order
(``result.calls``). The pytest fixture ``bt_tree`` (:mod:`bt_clutter.pytest_plugin`,
installed with the package) writes a tree into the test's folder and runs it.

This module is a plugin (imported whenever the registry starts): the runner is
imported only when :func:`run` is called.
"""

from __future__ import annotations

import math
import tempfile
import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from py_trees.common import Status

from bt_clutter.clock import SimClock
from bt_clutter.context import Event, PrimitiveCall, Transition
from bt_clutter.params import choice_error, describe, param
from bt_clutter.primitive import (
    Execution,
    FailureReason,
    Plan,
    PrimitiveFailure,
    planning_node,
)
from bt_clutter.registry import Registry, register_primitive, register_world
from bt_clutter.yamlsrc import did_you_mean

if TYPE_CHECKING:
    from bt_clutter.loader import LoadedTree

__all__ = ["ClockWorld", "Outcome", "PrimitiveCall", "ScriptedParams", "ScriptedPlan",
           "ScriptedPrimitive", "Status", "TreeResult", "check_outcome", "parse_outcome",
           "run"]


class ClockWorld:
    """A world with a simulated clock, no sensors and a robot that only counts."""

    slot_metrics: ClassVar[Mapping[str, str]] = {}

    def __init__(self, seed: int = 0) -> None:
        self.clock = SimClock()
        self.robot = self
        self.seed = seed
        self.moves = 0
        self.halts = 0

    def observe(self) -> dict[str, Any]:
        return {"time": self.clock.now, "moves": self.moves}

    def metrics(self) -> dict[str, Any]:
        return {"moves": self.moves, "halts": self.halts}

    def progress(self) -> str:
        return f"moves {self.moves}"

    def log_to(self, recorder: Any) -> None:
        recorder.scalar("world/moves", self.moves)

    def halt(self) -> None:
        self.halts += 1

    def idle(self, seconds: float) -> None:
        self.clock.advance(seconds)

    def close(self) -> None: ...


@register_world("clock", doc="A world with only a simulated clock (pure-logic trees, tests).")
def make_clock_world(scene: Any, seed: int, gui: bool = False) -> ClockWorld:
    return ClockWorld(seed)


# ----------------------------------------------------------------- scripted outcomes

STATUSES = ("success", "failure", "running")
REASONS = tuple(r.value for r in FailureReason)
ENTRY_KEYS = ("status", "reason", "steps", "duration", "in_plan")


@dataclass(frozen=True)
class Outcome:
    """One entry of ``outcomes``; what it leaves out comes from the node's ``steps``,
    ``dt``, ``fail`` and ``fail_in_plan``."""

    status: str = "success"  # success | failure | running (until the tree halts it)
    reason: str | None = None  # of a failure
    steps: int | None = None  # ticks the execution takes
    duration: float | None = None  # simulated seconds it takes in all
    in_plan: bool | None = None  # a failure while planning


def parse_outcome(entry: Any) -> Outcome:
    """An ``outcomes`` entry -> :class:`Outcome`; ValueError says what is wrong with it.

    ``success``, ``failure`` and ``running`` are statuses; a failure reason
    (``empty_grasp``) is a failure with that reason; a mapping sets any of
    ``status``, ``reason``, ``steps``, ``duration`` and ``in_plan``.
    """
    if isinstance(entry, str):
        if entry in STATUSES:
            return Outcome(entry)
        if entry in REASONS:
            return Outcome("failure", entry)
        raise ValueError(f"expected a status ({', '.join(STATUSES)}), a failure reason or a "
                         f"mapping, got {describe(entry)}"
                         f"{did_you_mean(entry, STATUSES + REASONS)}")
    if not isinstance(entry, Mapping):
        raise ValueError(f"expected a status ({', '.join(STATUSES)}), a failure reason or a "
                         f"mapping {{{', '.join(ENTRY_KEYS)}}}, got {describe(entry)}")
    for key in entry:
        if key not in ENTRY_KEYS:
            raise ValueError(f"has no key {key!r}{did_you_mean(str(key), ENTRY_KEYS)}; "
                             f"its keys: {', '.join(ENTRY_KEYS)}")
    reason, in_plan = entry.get("reason"), entry.get("in_plan")
    status = entry.get("status", "failure" if reason is not None or in_plan else "success")
    if status not in STATUSES:
        raise ValueError(f"status {choice_error(status, STATUSES)}")
    if reason is not None and reason not in REASONS:
        raise ValueError(f"reason {choice_error(reason, REASONS)}")
    if in_plan is not None and not isinstance(in_plan, bool):
        raise ValueError(f"in_plan expected a boolean, got {describe(in_plan)}")
    if status != "failure" and (reason is not None or in_plan):
        raise ValueError(f"'reason' and 'in_plan' are for status failure, not {status}")
    steps, duration = entry.get("steps"), entry.get("duration")
    if steps is not None and (not isinstance(steps, int) or isinstance(steps, bool)
                              or steps < 0):
        raise ValueError(f"steps expected a whole number of ticks >= 0, got {describe(steps)}")
    if duration is not None and (not isinstance(duration, int | float)
                                 or isinstance(duration, bool) or duration < 0):
        raise ValueError(f"duration expected simulated seconds >= 0, got {describe(duration)}")
    if status == "running" and (steps is not None or duration is not None):
        raise ValueError("a running outcome never ends: 'steps' and 'duration' do not apply")
    if steps == 0 and duration:
        raise ValueError("a duration needs at least one step")
    return Outcome(status, reason, steps, None if duration is None else float(duration),
                   in_plan)


def check_outcome(entry: Any) -> str | None:
    """``parse_outcome``'s complaint about ``entry``, or None (the loader's item check)."""
    try:
        parse_outcome(entry)
    except ValueError as exc:
        return str(exc)
    return None


@dataclass(frozen=True)
class ScriptedParams:
    """Parameters of ``testing.scripted``."""

    steps: int = param(1, doc="ticks the execution takes", minimum=0)
    dt: float = param(0.1, doc="simulated seconds per tick", minimum=0.0, unit="s")
    fail: str | None = param(None, doc="failure reason to end with (null: succeed)",
                             choices=REASONS)
    fail_in_plan: bool = param(False, doc="fail while planning instead")
    outcomes: list[Any] | None = param(
        None, item_check=check_outcome,
        doc="one outcome per execution of the node, in order, the last repeating: success, "
            "failure, running, a failure reason, or {status, reason, steps, duration, "
            "in_plan}; what an entry leaves out comes from steps, dt, fail, fail_in_plan")


@dataclass(kw_only=True)
class ScriptedPlan(Plan):
    steps: int
    dt: float
    fail: str | None
    running: bool = False  # run until halted
    ticks: tuple[float, ...] = ()  # simulated seconds of each tick (empty: steps of dt)
    detail: str = "scripted failure"


def tick_lengths(outcome: Outcome, params: ScriptedParams) -> tuple[float, ...]:
    """The simulated seconds of each tick of an execution: ``steps`` ticks of ``dt``;
    a ``duration`` in ticks of ``dt`` (the last shorter), or over ``steps`` equal ticks."""
    if outcome.duration is None:
        steps = params.steps if outcome.steps is None else outcome.steps
        return (params.dt,) * steps
    if outcome.steps is not None:
        return (outcome.duration / outcome.steps,) * outcome.steps if outcome.steps else ()
    if params.dt <= 0 or outcome.duration == 0:
        return (outcome.duration,)
    count = max(1, math.ceil(outcome.duration / params.dt - 1e-9))
    return (params.dt,) * (count - 1) + (outcome.duration - params.dt * (count - 1),)


@register_primitive("testing.scripted", params=ScriptedParams)
class ScriptedPrimitive:
    """A test double: a fixed outcome, or the next of `outcomes` at each execution.

    A fixed outcome is `steps` ticks of `dt`, then success or the failure `fail`;
    `outcomes` are played one per execution of the node, the last repeating."""

    def __init__(self) -> None:
        self.executions: dict[str | None, int] = {}  # node path -> executions planned

    def plan(self, belief: Any, target: Any, params: ScriptedParams) -> ScriptedPlan:
        if not params.outcomes:
            if params.fail and params.fail_in_plan:
                raise PrimitiveFailure(params.fail, "scripted planning failure")
            return ScriptedPlan("testing.scripted", target, steps=params.steps, dt=params.dt,
                                fail=params.fail)
        node = planning_node()
        index = self.executions.get(node, 0)
        self.executions[node] = index + 1
        count = len(params.outcomes)
        outcome = parse_outcome(params.outcomes[min(index, count - 1)])
        detail = f"scripted outcome {min(index, count - 1) + 1} of {count}"
        reason = outcome.reason or params.fail or FailureReason.ERROR.value
        in_plan = params.fail_in_plan if outcome.in_plan is None else outcome.in_plan
        if outcome.status == "failure" and in_plan:
            raise PrimitiveFailure(reason, detail)
        ticks = tick_lengths(outcome, params)
        return ScriptedPlan("testing.scripted", target, steps=len(ticks), dt=params.dt,
                            fail=reason if outcome.status == "failure" else None,
                            running=outcome.status == "running", ticks=ticks, detail=detail)

    def execute(self, robot: Any, plan: ScriptedPlan) -> Execution:
        ticks = plan.ticks or (plan.dt,) * plan.steps
        for seconds in ticks:
            robot.clock.advance(seconds)
            yield
        while plan.running:
            robot.clock.advance(plan.dt)
            yield
        if plan.fail:
            raise PrimitiveFailure(plan.fail, plan.detail)
        robot.moves += 1
        return {"target": plan.target}

    def halt(self, robot: Any) -> None:
        robot.halt()


# ----------------------------------------------------------------- running a tree


@dataclass
class TreeResult:
    """What a run of a tree did: :func:`run`'s answer.

    ``summary`` is the run's summary (``bt-clutter run --json``); ``calls`` every
    primitive execution in the order they ended; ``events`` and ``transitions`` the
    run's event log and status changes; ``nodes`` every node's unique path.
    """

    summary: dict[str, Any]
    calls: list[PrimitiveCall] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    transitions: list[Transition] = field(default_factory=list)
    nodes: list[str] = field(default_factory=list)
    ticked: dict[str, list[Status]] = field(default_factory=dict)  # path -> per tick

    @property
    def status(self) -> str:
        """``success``, ``failure``, ``max_ticks``, ``interrupted`` or ``error``."""
        return str(self.summary["status"])

    @property
    def reason(self) -> str:
        return str(self.summary["reason"])

    @property
    def ticks(self) -> int:
        return int(self.summary["ticks"])

    @property
    def primitives(self) -> dict[str, Any]:
        """Per slot: implementation, executions, successes, failures by reason."""
        return dict(self.summary["primitives"])

    def node(self, name: str) -> str:
        """The unique path of the node ``name`` names: its path, or the end of it (its
        name, ``grasp``, or more of it, ``grasp twice/grasp``; an unnamed primitive node,
        ``grasp(steps=3)``, also by its slot) when only one node's ends so. LookupError
        otherwise, listing the candidates."""
        if name in self.ticked:
            return name
        found = [p for p in self.nodes if ("/" + p).endswith("/" + name)
                 or p.endswith(")") and p.rpartition("/")[2].startswith(name + "(")]
        if len(found) == 1:
            return found[0]
        if found:
            raise LookupError(f"{name!r} names {len(found)} nodes: {', '.join(found)}; "
                              "give more of the path")
        leaves = {p.rsplit("/", 1)[-1] for p in self.nodes}
        raise LookupError(f"no node {name!r}{did_you_mean(name, leaves | set(self.nodes))}; "
                          f"the nodes: {', '.join(self.nodes)}")

    def statuses(self, name: str) -> list[Status]:
        """The node's status at the end of each tick: element 0 is tick 1."""
        return list(self.ticked[self.node(name)])

    def calls_of(self, name: str) -> list[PrimitiveCall]:
        """The executions of slot ``name``, or of the node it names."""
        if any(c.slot == name for c in self.calls) or name in self.primitives:
            return [c for c in self.calls if c.slot == name]
        path = self.node(name)
        return [c for c in self.calls if c.node == path]


def in_order(root: Any) -> list[Any]:
    """The nodes under ``root``, each before its children (as the tree is written)."""
    return [root, *(n for child in getattr(root, "children", []) for n in in_order(child))]


def is_text(tree: str | Path) -> bool:
    """Whether ``tree`` is YAML text rather than a file (a string of several lines)."""
    return isinstance(tree, str) and "\n" in tree.strip()


def run(tree: str | Path, *, params: Mapping[str, Any] | None = None,
        primitives: Mapping[str, str] | None = None, world: str | None = None,
        seed: int = 0, max_ticks: int | None = None, registry: Registry | None = None,
        on_tick: Callable[[int, LoadedTree], None] | None = None,
        folder: str | Path | None = None, name: str = "tree.yaml",
        **options: Any) -> TreeResult:
    """Run ``tree`` to its end and return what it did.

    ``tree`` is a file, a shipped tree's name, or YAML text (several lines; written,
    dedented, to ``folder``/``name``, by default a temporary folder removed after the
    run, so the text's includes and doubles must then be given by absolute path or
    shipped name). ``params``, ``primitives`` (slot -> implementation) and ``world``
    override the tree's, as ``--param``, ``--primitive`` and ``--world`` do; ``on_tick``
    is called after each tick, like :func:`bt_clutter.runner.run_tree`'s, which gets
    the other ``options`` (``world_params``, ``pins``, ``record``...).

    Raises :class:`~bt_clutter.yamlsrc.SourceFileError` for an invalid tree, every
    problem with its position.
    """
    if not is_text(tree):
        return _run(tree, params, primitives, world, seed, max_ticks, registry, on_tick,
                    options)
    text = textwrap.dedent(str(tree)).lstrip("\n")
    if folder is not None:
        path = Path(folder) / name
        path.write_text(text, encoding="utf-8")
        return _run(path, params, primitives, world, seed, max_ticks, registry, on_tick,
                    options)
    with tempfile.TemporaryDirectory(prefix="bt-tree-") as scratch:
        path = Path(scratch) / name
        path.write_text(text, encoding="utf-8")
        return _run(path, params, primitives, world, seed, max_ticks, registry, on_tick,
                    options)


def _run(tree: str | Path, params: Mapping[str, Any] | None,
         primitives: Mapping[str, str] | None, world: str | None, seed: int,
         max_ticks: int | None, registry: Registry | None,
         on_tick: Callable[[int, LoadedTree], None] | None,
         options: Mapping[str, Any]) -> TreeResult:
    from bt_clutter.runner import run_tree  # the runner loads numpy and more: only now

    watched: dict[str, Any] = {}
    ticked: dict[str, list[Status]] = {}

    def watch(tick: int, loaded: LoadedTree) -> None:
        if "loaded" not in watched:
            watched["loaded"] = loaded
            watched["nodes"] = [(loaded.paths.get(id(n), n.name), n)
                                for n in in_order(loaded.root)]
            for path, _ in watched["nodes"]:
                ticked[path] = []
        for path, node in watched["nodes"]:
            ticked[path].append(node.status)
        if on_tick is not None:
            on_tick(tick, loaded)

    summary = run_tree(tree, params=params, primitives=primitives, world_type=world,
                       seed=seed, max_ticks=max_ticks, registry=registry, on_tick=watch,
                       **options)
    loaded: LoadedTree | None = watched.get("loaded")
    if loaded is None:  # ended before its first tick was over
        return TreeResult(summary)
    state = loaded.ctx.run
    return TreeResult(summary, list(state.calls), list(state.events), list(state.transitions),
                      [path for path, _ in watched["nodes"]], ticked)

