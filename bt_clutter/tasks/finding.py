"""Node types of finding one described brick on the tabletop (``trees/find_brick.yaml``).

The tree looks for "a red 2x4" that may be buried in a pile: it picks it as soon as
perception shows one pickable, else perturbs the region most likely to hide it and
looks again. All three nodes read perception output (the ``belief``) and what the
robot senses, never the simulator::

    - find_described: {color: red, size: 2x4, into: grasp}       # SUCCESS: a grasp
    - choose_hiding_perturbation: {color: red, size: 2x4}        # else: where to dig
    - described_binned: {color: red, size: 2x4}                  # done?

* ``find_described`` — SUCCESS when a brick perceived with the description has a
  feasible grasp (:func:`~bt_clutter.geometry.grasp.pickable_bricks`, as
  ``list_pickable``); writes that grasp to ``into`` (nearest the bins first) and
  every pickable brick's id to ``pickable_ids``.
* ``choose_hiding_perturbation`` — scores the regions by how likely they hide the
  brick (:mod:`bt_clutter.geometry.hiding`) and writes, for the best-scoring region
  with a reachable candidate, the spread or tumble the push model expects to be best
  there: the same candidates and predictions as ``choose_perturbation``, restricted
  to that region, ranked first by what uncovers the brick (:func:`uncovering_key`),
  then as ``choose_perturbation`` ranks them.
* ``described_binned`` — SUCCESS once a ``pick_drop`` succeeded (the gripper held a
  brick from the grasp to the bin) on a brick perceived with the description; sets
  the run metric ``binned_sensed``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from py_trees.common import Status

from bt_clutter.contracts import HasArm
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES, COLORS
from bt_clutter.geometry.grasp import pickable_bricks
from bt_clutter.geometry.hiding import COLOUR_WEIGHT, HIDDEN_WEIGHT, MATCH_WEIGHT, hiding_scores
from bt_clutter.nodes.base import Node
from bt_clutter.params import Param
from bt_clutter.registry import register_node
from bt_clutter.tasks.perturbation import Candidate
from bt_clutter.tasks.sorting import PERTURBATION_PARAMS, _belief, _gripper, best_perturbation

DESCRIPTION: dict[str, Param] = {
    "color": Param(str, "red", "colour of the brick to find", choices=tuple(COLORS)),
    "size": Param(str, "2x4", "size class of the brick to find", choices=tuple(BRICK_SIZES)),
}
SENSED_METRIC = "binned_sensed"
# A brick whose top is this many brick heights above the table lies on another.
ON_TOP = 1.5


def matches(brick: Any, color: str, size: str) -> bool:
    """Whether a perceived brick fits the description."""
    return bool(brick.color == color and brick.size == size)


@register_node("find_described",
               params={**DESCRIPTION,
                       "into": Param(str, "grasp", "blackboard key receiving the grasp"),
                       # False by default: a pickable brick has nothing on it, so a
                       # partly seen top face is mostly depth noise; requiring the claim
                       # cost more digging than it saved (docs/tasks/find-brick.md)
                       "known_size": Param(bool, False, "pick only a brick whose size "
                                           "perception claims (size_known: its top face "
                                           "seen whole); false: its best guess too")},
               reads=("belief",), writes=("$into", "pickable_ids"), requires=(HasArm,),
               doc="SUCCESS when a brick perceived with the description (`color`, `size`) is "
                   "pickable; writes its grasp to `into` and every pickable brick's id to "
                   "`pickable_ids`.")
class FindDescribed(Node):
    """Feasibility as ``list_pickable``: the fingers fit beside the brick without touching
    anything else and nothing lies on it. Of several matches, the one nearest the bins
    (the shortest carry) is taken."""

    def update(self) -> Status:
        belief = _belief(self)
        color, size = self.params["color"], self.params["size"]
        grasps = pickable_bricks(belief, _gripper(self))
        self.write("pickable_ids", sorted(grasps))
        # A guessed size (a top face partly hidden) is no match to pick: a 2x2 half under
        # a neighbour can read as a 2x4; the digging nodes still treat it as a suspect.
        claimed = (lambda b: bool(getattr(b, "size_known", True))) if self.params["known_size"] \
            else (lambda b: True)
        found = [g for bid, g in grasps.items()
                 if matches(belief.brick(bid), color, size) and claimed(belief.brick(bid))]
        if not found:
            seen = sum(1 for b in belief.bricks if matches(b, color, size))
            guessed = sum(1 for bid in grasps if matches(belief.brick(bid), color, size))
            if guessed:
                return self.fail(f"a {color} {size} is pickable but its size is only a guess "
                                 "(its top face is partly hidden)")
            return self.fail(f"a {color} {size} is seen but not pickable" if seen
                             else f"no {color} {size} in view")
        found.sort(key=lambda g: (float(g.xy[1]), float(g.xy[0]), g.brick))
        self.write(self.params["into"], found[0])
        return Status.SUCCESS


def suspects(belief: Any, region: Any, color: str, size: str,
             pickable: list[int]) -> tuple[set[int], set[int]]:
    """The region's bricks seen with the description but not pickable, and its other
    bricks of the colour that are not pickable (perhaps the brick, partly seen)."""
    can = set(pickable)
    bricks = [b for b in belief.bricks_in(region) if b.id not in can]
    match = {b.id for b in bricks if matches(b, color, size)}
    return match, {b.id for b in bricks if b.color == color} - match


def covering_bricks(belief: Any, region: Any, ids: set[int]) -> set[int]:
    """The region's bricks lying on any of ``ids``: higher by more than half a brick,
    their centre over its footprint (perception's pose and extent)."""
    bricks = belief.bricks_in(region)
    under = [b for b in bricks if b.id in ids]
    out = set()
    for b in bricks:
        for u in under:
            if b.id == u.id or float(b.top_z) < float(u.top_z) + BRICK_HEIGHT / 2:
                continue
            d = np.asarray(b.centroid, float)[:2] - np.asarray(u.centroid, float)[:2]
            c, s = math.cos(float(u.yaw)), math.sin(float(u.yaw))
            along, across = d[0] * c + d[1] * s, -d[0] * s + d[1] * c
            if abs(along) <= float(u.extent[0]) / 2 and abs(across) <= float(u.extent[1]) / 2:
                out.add(b.id)
    return out


def uncovering_key(belief: Any, region: Any, color: str, size: str,
                   pickable: list[int]) -> Callable[[Candidate], tuple[int, ...]]:
    """Sort key of a region's candidates for the search (smaller first): those the push
    model expects to make a covered match pickable; then, when perception shows a
    brick lying on a suspect, tumbles (the thesis' answer to a pile: push its top brick
    off at its own height -- a spread of the brick on top drags the one beneath along,
    which the push model does not predict); then those that move the bricks lying on a
    match (what covers it); then the same for the other bricks of the colour (a
    match partly seen); then those moving more of the bricks that lie on others (what
    hides the volume beneath). A candidate that frees most bricks in general does not
    uncover the one sought."""
    match, colour = suspects(belief, region, color, size, pickable)
    on_match = covering_bricks(belief, region, match)
    on_colour = covering_bricks(belief, region, colour)
    layer = float(belief.table_z) + ON_TOP * BRICK_HEIGHT
    tops = {b.id for b in belief.bricks_in(region) if float(b.top_z) > layer}

    covered = bool(on_match or on_colour)

    def key(c: Candidate) -> tuple[int, ...]:
        o = c.outcome
        tumble = int(covered and c.kind == "tumble")
        return (-len(match & o.pickable), -tumble, -len(on_match & o.moved),
                -len(colour & o.pickable), -len(on_colour & o.moved), -len(tops & o.moved))

    return key


@register_node("choose_hiding_perturbation",
               params={**DESCRIPTION, **PERTURBATION_PARAMS,
                       "match_weight": Param(float, MATCH_WEIGHT, "score per brick seen with "
                                             "the description but not pickable", minimum=0.0),
                       "colour_weight": Param(float, COLOUR_WEIGHT, "score per brick of the "
                                              "colour seen with the other size", minimum=0.0),
                       "hidden_weight": Param(float, HIDDEN_WEIGHT, "score per described "
                                              "brick that fits in the hidden volume",
                                              minimum=0.0)},
               reads=("belief", "pickable_ids"),
               writes=("$into", "$kind", "hiding_region"), requires=(HasArm,),
               doc="Perturb the region most likely to hide the described brick (covered "
                   "matches, bricks of its colour, hidden volume under a pile) with the "
                   "spread or tumble the push model expects to be best there; FAILURE "
                   "when no region can hide it.")
class ChooseHidingPerturbation(Node):
    """Regions are tried best-scoring first; the first with a reachable candidate wins, so
    an unreachable pile does not stop the search while another region may hide it."""

    def update(self) -> Status:
        belief = _belief(self)
        pickable = list(self.read("pickable_ids", []))
        weights = {k: self.params[k] for k in ("match_weight", "colour_weight",
                                               "hidden_weight")}
        scores = hiding_scores(belief, self.params["color"], self.params["size"], pickable,
                               **weights)
        if not scores:
            return self.fail(f"no region can hide a {self.params['color']} "
                             f"{self.params['size']}")
        for s in scores:
            region = belief.region(s.region)
            key = uncovering_key(belief, region, self.params["color"], self.params["size"],
                                 pickable)
            # The suspects' spreads, and those of the bricks on them, are candidates too,
            # however few neighbours they have.
            match, colour = suspects(belief, region, self.params["color"],
                                     self.params["size"], pickable)
            near = match | colour
            if best_perturbation(self, belief, [region], pickable, key,
                                 sorted(near | covering_bricks(belief, region, near))) is not None:
                self.write("hiding_region", s.region)
                self.ctx.event(self.name, "hiding", s.describe())
                return Status.SUCCESS
        return self.fail(f"no reachable perturbation of the {len(scores)} region(s) that "
                         "may hide it")


@register_node("described_binned", params=dict(DESCRIPTION),
               reads=("last_outcome",),
               doc="SUCCESS once a pick_drop succeeded on a brick perceived with the "
                   "description (run metric `binned_sensed`).")
class DescribedBinned(Node):
    """What the robot knows: perception's label of the brick it planned to pick, and a
    pick that held it from the grasp to the bin (``pick_drop``'s success). The run
    metric is shared by every such node of the run, so the first success is never
    missed, whichever node reads ``last_outcome`` next."""

    def __init__(self, name: str, ctx: Any, **params: Any) -> None:
        super().__init__(name, ctx, **params)
        ctx.run.metrics.setdefault(SENSED_METRIC, 0)

    def update(self) -> Status:
        metrics = self.ctx.run.metrics
        outcome = self.read("last_outcome", None)
        if (not metrics.get(SENSED_METRIC) and isinstance(outcome, dict)
                and outcome.get("color") == self.params["color"]
                and outcome.get("size") == self.params["size"] and "label" in outcome):
            metrics[SENSED_METRIC] = 1
        if metrics.get(SENSED_METRIC):
            return Status.SUCCESS
        return self.fail(f"no {self.params['color']} {self.params['size']} binned yet")
