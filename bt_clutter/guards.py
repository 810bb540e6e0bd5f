"""Exception guards on every node: an exception becomes that node's FAILURE, not a crash.

    guard_tree(root, report)     # report(node, exc, "update") is called for each error

After guarding, an exception raised by a node's ``initialise``, ``update`` or
``terminate`` (a py_trees behaviour reading an unset blackboard key, a
primitive's bug) is reported and the node returns FAILURE with the error as its
feedback message, so the tree's fallbacks run on the same tick.

How, per kind of node, at (almost) no cost per tick:

* leaves and decorators that use py_trees' own ``tick`` get a copy of it whose
  calls into the node's hooks sit in ``try`` blocks. A ``try`` costs nothing in
  CPython 3.11+ until it catches, whereas wrapping each hook in a function adds a
  Python call per node per tick (``bt-clutter bench executive`` measures both);
* nodes with a ``tick`` of their own that is not py_trees' (the project's
  ``repeat_until``, ``for_each``, plugins' composites) run inside a guarding
  generator;
* py_trees' composites (sequence, selector, parallel, one_shot) run py_trees'
  own logic, which raises nothing; their children are guarded;
* a ``terminate`` that is not py_trees' own is wrapped (it runs once per
  completion, not per tick).

The copies follow py_trees 2.6 (``pyproject.toml`` pins ``py-trees<2.7``);
``tests/bt_clutter/test_guards.py`` ticks the parity trees guarded and unguarded
and compares every status.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Iterator
from types import MethodType
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status
from py_trees.decorators import Decorator

Report = Callable[[Behaviour, Exception, str], str]  # returns the feedback message


def _py_trees_class(cls: type) -> bool:
    return cls.__module__.startswith("py_trees.")


def _hook_name(exc: BaseException) -> str:
    """The node hook an exception came from (the frame the guard called)."""
    tb = exc.__traceback__
    return tb.tb_next.tb_frame.f_code.co_name if tb is not None and tb.tb_next else "tick"


# Who to tell about a node's exception: looked up only when one is caught.
_REPORTS: weakref.WeakKeyDictionary[Behaviour, Report] = weakref.WeakKeyDictionary()


def _fail(node: Any, exc: Exception, where: str | None = None) -> Status:
    report = _REPORTS.get(node)
    message = f"{type(exc).__name__} in {where or _hook_name(exc)}: {exc}"
    node.feedback_message = report(node, exc, where or _hook_name(exc)) if report else message
    return Status.FAILURE


# The two copies below add nothing to py_trees' own on the path without an exception
# but one call (the try blocks are free), so guarded trees tick as fast as unguarded ones.


def _finish(self: Any, new_status: Status) -> None:
    """The end of py_trees 2.6's tick: an invalid status becomes INVALID (logged), a
    finished node stops, the status is set."""
    if new_status not in list(Status):  # as py_trees does (same cost)
        self.logger.error(f"A behaviour returned an invalid status, setting to INVALID [{new_status}][{self.name}]")
        new_status = Status.INVALID
    if new_status != Status.RUNNING:
        self.stop(new_status)
    self.status = new_status


def _guarded_behaviour_tick(self: Any) -> Iterator[Behaviour]:
    """py_trees 2.6 ``Behaviour.tick`` with the node's hooks guarded."""
    self.logger.debug(f"{self.__class__.__name__}.tick()")
    try:
        if self.status != Status.RUNNING:
            self.initialise()
        # don't set self.status yet, terminate() may need to check what the current state is first
        new_status = self.update()
    except Exception as exc:
        new_status = _fail(self, exc)
    _finish(self, new_status)
    yield self


def _guarded_decorator_tick(self: Any) -> Iterator[Behaviour]:
    """py_trees 2.6 ``Decorator.tick`` with the decorator's own hooks guarded."""
    self.logger.debug(f"{self.__class__.__name__}.tick()")
    if self.status != Status.RUNNING:
        try:
            self.initialise()
        except Exception as exc:  # the child is not ticked by a decorator that failed to start
            self.stop(_fail(self, exc))
            yield self
            return
    yield from self.decorated.tick()
    try:
        new_status = self.update()
    except Exception as exc:
        new_status = _fail(self, exc)
    _finish(self, new_status)
    yield self


def _custom_tick(original: Callable[[Any], Iterator[Behaviour]]) -> Callable[[Any], Iterator[Behaviour]]:
    def tick(self: Any) -> Iterator[Behaviour]:
        try:
            yield from original(self)
        except Exception as exc:
            status = _fail(self, exc, "tick")
            try:
                self.stop(status)
            except Exception as stop_error:  # already failing: report it and go on
                _fail(self, stop_error, "stop")
            self.status = status
            yield self

    return tick


def _terminate(original: Callable[[Any, Status], None]) -> Callable[[Any, Status], None]:
    def terminate(self: Any, new_status: Status) -> None:
        try:
            original(self, new_status)
        except Exception as exc:
            message = self.feedback_message
            _fail(self, exc, "terminate")
            self.feedback_message = message  # the node's own outcome stands

    return terminate


def guard(node: Behaviour, report: Report) -> None:
    """Guard one node (see the module docstring); idempotent."""
    first = node not in _REPORTS
    _REPORTS[node] = report
    if not first:
        return
    cls = type(node)
    # Bound to the node itself: a subclass swapped in with ``__class__`` would cost
    # more (measured: the instance's attributes lose their fast inline layout).
    if cls.tick is Behaviour.tick:
        node.tick = MethodType(_guarded_behaviour_tick, node)  # type: ignore[method-assign]
    elif cls.tick is Decorator.tick:
        node.tick = MethodType(_guarded_decorator_tick, node)  # type: ignore[method-assign]
    elif not _py_trees_class(cls):
        node.tick = MethodType(_custom_tick(cls.tick), node)  # type: ignore[method-assign]
    if not _py_trees_class(cls) and cls.terminate is not Behaviour.terminate:
        node.terminate = MethodType(_terminate(cls.terminate), node)  # type: ignore[method-assign]
    # Behaviour.stop() re-creates ``self.iterator`` from ``self.tick``: use the guarded one.
    node.iterator = node.tick()


def guard_tree(root: py_trees.behaviour.Behaviour, report: Report) -> None:
    """Guard every node of the tree under ``root``."""
    for node in root.iterate():
        guard(node, report)
