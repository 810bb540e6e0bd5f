"""Node types of the sorting task (thesis chapter 2): region-state checks and lists.

They read the tabletop belief (``beliefs.table.TableBelief``) written by
``observe`` and never look at the simulator; ``list_pickable`` and
``choose_perturbation`` also need the robot's self-knowledge (its gripper, its IK),
so they require a world with an arm (``HasArm``). The tree decides what to do with
them (``trees/sort.yaml``, ``trees/naive_sort.yaml``)::

    - list_regions: {into: regions, states: [cluttered, piled]}
    - for_each:
        items: regions
        as: region
        child:
          selector:
            - sequence: [{region_is: {state: cluttered}}, {primitive: {slot: spread, target: region}}]
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from py_trees.common import Status

from bt_clutter.beliefs.table import RegionState
from bt_clutter.contracts import HasArm
from bt_clutter.domain.gripper import GripperGeometry
from bt_clutter.geometry.grasp import pickable_bricks
from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.registry import register_node
from bt_clutter.tasks.perturbation import (
    MAX_BRICKS,
    Candidate,
    rank_candidates,
    reachable,
    regions_without_pickable,
)

# The states a tree names (its YAML strings), in the enum's order.
STATES = tuple(state.value for state in RegionState)


def _belief(node: Node) -> Any:
    belief = node.read("belief", None)
    if belief is None:
        raise KeyError("no belief yet: observe first")
    return belief


@register_node("table_clear", reads=("belief",),
               doc="SUCCESS when the belief shows no brick left on the table.")
class TableClear(Node):
    def update(self) -> Status:
        belief = self.read("belief", None)
        if belief is None:
            return self.fail("not observed yet")
        if not belief.bricks:
            return Status.SUCCESS
        return self.fail(f"{len(belief.bricks)} bricks on the table")


@register_node("region_is",
               params={"state": Param(str, choices=STATES),
                       "region": Param(str, "region", "blackboard key of the region")},
               reads=("$region",),
               doc="SUCCESS when the region in blackboard `region` is in `state`.")
class RegionIs(Node):
    @staticmethod
    def display_name(params: dict[str, Any]) -> str:
        return f"region_is:{params.get('state')}"

    def update(self) -> Status:
        region = self.read(self.params["region"], None)
        if region is None:
            return self.fail("no region")
        if region.state == RegionState(self.params["state"]):
            return Status.SUCCESS
        return self.fail(f"region {region.id} is {region.state.value}")


@register_node("region_larger",
               params={"than": Param(int, 6, "SUCCESS when the region holds more bricks than this"),
                       "region": Param(str, "region", "blackboard key of the region")},
               reads=("$region",),
               doc="SUCCESS when the region in blackboard `region` holds more than `than` bricks.")
class RegionLarger(Node):
    def update(self) -> Status:
        region = self.read(self.params["region"], None)
        if region is None:
            return self.fail("no region")
        n = len(region.brick_ids)
        if n > self.params["than"]:
            return Status.SUCCESS
        return self.fail(f"region {region.id} holds {n} bricks")


@register_node("list_regions",
               params={"into": Param(str, "regions", "blackboard key receiving the list"),
                       "states": Param(list, list(STATES), "region states to include",
                                       item_choices=STATES)},
               reads=("belief",), writes=("$into",),
               doc="Write the belief's regions in the given states (largest first) to `into`.")
class ListRegions(Node):
    def update(self) -> Status:
        belief = _belief(self)
        wanted = {RegionState(s) for s in self.params["states"]}
        regions = [r for r in belief.regions if r.state in wanted]
        regions.sort(key=lambda r: (-len(r.brick_ids), r.id))
        self.write(self.params["into"], regions)
        return Status.SUCCESS


@register_node("list_bricks",
               params={"into": Param(str, "bricks", "blackboard key receiving the list"),
                       "isolated_only": Param(bool, False, "only bricks of uncluttered regions")},
               reads=("belief",), writes=("$into",),
               doc="Write the belief's bricks (optionally only isolated ones) to `into`.")
class ListBricks(Node):
    def update(self) -> Status:
        belief = _belief(self)
        bricks = belief.isolated_bricks() if self.params["isolated_only"] else list(belief.bricks)
        # Nearest to the robot first: shorter carries, fewer sweeps over the pile.
        bricks.sort(key=lambda b: (float(b.centroid[0]), float(b.centroid[1])))
        self.write(self.params["into"], bricks)
        return Status.SUCCESS


def largest_clutter(regions: Any) -> int:
    """Bricks in the largest region that is not uncluttered (0 when there is none)."""
    sizes = [len(r.brick_ids) for r in regions if r.state != RegionState.UNCLUTTERED]
    return max(sizes, default=0)


@register_node("check_progress",
               params={"patience": Param(int, 4, "rounds without progress before giving up"),
                       "slot": Param(str, "pick_drop", "primitive slot whose successes count")},
               reads=("belief",),
               doc="FAILURE ('no progress possible') after `patience` rounds without progress.")
class CheckProgress(Node):
    """Ends a sorting loop that cannot improve: the thesis' loop runs until the
    table is clear, which a brick out of reach would make endless.

    A round made progress when the robot sensed a successful pick-and-drop
    (the slot's success count grew), the belief shows fewer bricks than
    ever before, or its largest cluttered or piled region holds fewer bricks
    than ever before (a big pile being taken apart: at 857 bricks/m² several
    rounds of tumbling and spreading can pass before the first brick is
    isolated, while the perceived count grows as hidden bricks appear).
    Perceived counts alone are not enough: spreading a pile reveals hidden
    bricks, so the count can stay level while bricks leave. Every criterion
    is a strict new minimum, so a loop without picks still ends.
    """

    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        self.fewest: int | None = None
        self.smallest_clutter: int | None = None
        self.successes = 0
        self.stalled = 0

    def update(self) -> Status:
        belief = _belief(self)
        count = len(belief.bricks)
        clutter = largest_clutter(belief.regions)
        stats = self.ctx.run.primitive_stats.get(self.params["slot"], {})
        successes = int(stats.get("successes", 0))
        progressed = (self.fewest is None or count < self.fewest or successes > self.successes
                      or (self.smallest_clutter is not None and clutter < self.smallest_clutter))
        self.fewest = count if self.fewest is None else min(self.fewest, count)
        self.smallest_clutter = (clutter if self.smallest_clutter is None
                                 else min(self.smallest_clutter, clutter))
        self.successes = successes
        if progressed:
            self.stalled = 0
            return Status.SUCCESS
        self.stalled += 1
        if self.stalled >= self.params["patience"]:
            reason = (f"no progress possible: {count} bricks left after "
                      f"{self.stalled} rounds without a successful pick")
            return self.fail(reason)
        return Status.SUCCESS


# --------------------------------------------------------------------------- the efficient sorter


def _gripper(node: Node) -> GripperGeometry:
    """The robot's gripper geometry (its self-knowledge)."""
    return node.ctx.world_as(HasArm).robot.gripper


@register_node("list_pickable",
               params={"into": Param(str, "pickable", "blackboard key receiving the grasps")},
               reads=("belief",), writes=("$into", "pickable_ids"), requires=(HasArm,),
               doc="Write a feasible grasp of every pickable brick (perception.grasp) to `into`, "
                   "nearest the bins first, and their brick ids to `pickable_ids`.")
class ListPickable(Node):
    """A brick is pickable when the fingers, opened to an approach width, fit beside it
    without touching anything else, whatever its region's state."""

    def update(self) -> Status:
        belief = _belief(self)
        grasps = list(pickable_bricks(belief, _gripper(self)).values())
        # The bins stand beside the table's -y edge: sweeping from there keeps carries short.
        grasps.sort(key=lambda g: (float(g.xy[1]), float(g.xy[0]), g.brick))
        self.write(self.params["into"], grasps)
        self.write("pickable_ids", [g.brick for g in grasps])
        return Status.SUCCESS


# The parameters every perturbation-choosing node shares (choose_perturbation here,
# choose_hiding_perturbation in bt_clutter.tasks.finding).
PERTURBATION_PARAMS: dict[str, Param] = {
    "into": Param(str, "perturbation", "blackboard key receiving the choice"),
    "kind": Param(str, "perturbation_kind", "key receiving 'spread' or 'tumble'"),
    "spread_slot": Param(str, "spread", "slot of the spread primitive"),
    "tumble_slot": Param(str, "tumble", "slot of the tumble primitive ('' : none)"),
    "max_bricks": Param(int, MAX_BRICKS, "most connected bricks per region whose spreads "
                                         "are compared"),
}


def best_perturbation(node: Node, belief: Any, regions: list[Any], pickable: list[int],
                      key: Callable[[Candidate], Any] | None = None,
                      include: list[int] | None = None) -> Candidate | None:
    """The reachable spread or tumble of ``regions`` the push model expects to leave most
    bricks pickable (:func:`~bt_clutter.tasks.perturbation.rank_candidates`), with the
    slots and limits of ``node``'s :data:`PERTURBATION_PARAMS`; written to its ``into``
    and ``kind`` keys and the event log. ``key`` (a candidate -> a sort key, smaller
    first) puts a task's own objective before that ranking, which breaks its ties;
    ``include``: bricks whose spreads are tried besides the most connected ones.
    None when no candidate is reachable."""
    prims = node.ctx.primitives
    spread = prims.get(node.params["spread_slot"]) if node.params["spread_slot"] else None
    tumble = prims.get(node.params["tumble_slot"]) if node.params["tumble_slot"] else None
    ranked = rank_candidates(belief, regions, spread, tumble, _gripper(node), pickable,
                             node.params["max_bricks"], include or ())
    if key is not None:
        ranked.sort(key=key)  # stable: the push model's ranking among equals
    robot = node.ctx.world_as(HasArm).robot
    for cand in ranked:
        if reachable(robot, cand.plan):
            node.write(node.params["into"], cand.choice)
            node.write(node.params["kind"], cand.kind)
            node.ctx.event(node.name, "chose", cand.describe())
            if node.ctx.recorder.enabled:
                node.ctx.recorder.text("world/plan/text", cand.describe())
            return cand
    return None


@register_node("choose_perturbation", params=PERTURBATION_PARAMS,
               reads=("belief", "pickable_ids"), writes=("$into", "$kind"), requires=(HasArm,),
               doc="Among the regions where no brick is pickable, the spread or tumble the push "
                   "model expects to leave most bricks pickable; FAILURE when no region needs one.")
class ChoosePerturbation(Node):
    def update(self) -> Status:
        belief = _belief(self)
        pickable = self.read("pickable_ids", [])
        regions = regions_without_pickable(belief, pickable)
        if not regions:
            return self.fail("every region has a pickable brick")
        if best_perturbation(self, belief, regions, pickable) is not None:
            return Status.SUCCESS
        return self.fail(f"no reachable perturbation of {len(regions)} region(s)")
