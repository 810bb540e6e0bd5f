"""contextual_search.yaml: a relocation the gripper cannot make (``blocked``) falls back to
the push slot with the same cell action; other failures do not."""

from __future__ import annotations

from typing import Any

import pytest

from bt_clutter import testing
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.registry import Registry, register_primitive


class _Refusing:
    reason: FailureReason
    params: dict = {}  # noqa: RUF012 - no parameters

    def plan(self, belief: Any, target: Any) -> Any:
        raise PrimitiveFailure(self.reason, "the gripper cannot do this one")

    def execute(self, robot: Any, plan: Any) -> Any:  # pragma: no cover - never planned
        yield


@register_primitive("test.relocate_blocked")
class RelocateBlocked(_Refusing):
    targets = ("action", "move")
    reason = FailureReason.BLOCKED


@register_primitive("test.relocate_collides")
class RelocateCollides(_Refusing):
    targets = ("action", "move")
    reason = FailureReason.COLLISION


@register_primitive("test.relocate_unreachable")
class RelocateUnreachable(_Refusing):
    targets = ("action", "move")
    reason = FailureReason.UNREACHABLE


REGISTRY = Registry.from_entry_points()
REGISTRY.add_plugin("tests", __name__)


def run(relocate: str) -> testing.TreeResult:
    return testing.run("contextual_search", seed=3, max_ticks=400, registry=REGISTRY,
                       params={"planner": "move-only"},
                       primitives={"relocate": relocate})


def test_a_blocked_relocation_is_pushed_towards_the_same_cell() -> None:
    result = run("test.relocate_blocked")
    relocations = [c for c in result.calls if c.slot == "relocate"]
    assert relocations and all(c.reason == "blocked" for c in relocations)
    for c in relocations:  # each refusal is followed by the push of the same action
        following = result.calls[result.calls.index(c) + 1]
        assert (following.slot, following.target) == ("push", c.target)
        assert following.primitive == "grid.relocate"  # the grid's push: a relocation
    assert result.status == "success"


@pytest.mark.parametrize("relocate, reason", [("test.relocate_collides", "collision"),
                                              ("test.relocate_unreachable", "unreachable")])
def test_any_other_failure_is_replanned_without_a_push(relocate: str, reason: str) -> None:
    result = run(relocate)
    assert any(c.slot == "relocate" and c.reason == reason for c in result.calls)
    assert not [c for c in result.calls if c.slot == "push"]
