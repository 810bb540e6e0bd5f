"""Choosing the perturbation that frees most bricks (the efficient sorter, issue 9).

The thesis spreads every cluttered region by one fixed rule (the brick with
most neighbours, the directions of smaller extent) and tumbles every piled
one. Here a region is perturbed only when no brick of it is pickable
(:mod:`bt_clutter.geometry.grasp`), and then by the candidate the push
model (:mod:`bt_clutter.geometry.push_model`) expects to leave most bricks
pickable:

* spreads of each of the region's ``max_bricks`` most connected bricks, pushed
  along one axis or along X then Y, in every direction;
* tumbles of a piled region along X and Y, both ways;

each planned by the primitive itself (so the model pushes what the robot
would), simulated, and ranked by (bricks pickable after, fewest bricks driven
out of reach) -- then, on ties, by fewer bricks left touching, then the
thesis' own rule first::

    ranked = rank_candidates(belief, regions, spread, tumble, PANDA_HAND, pickable_ids)
    ranked[0].choice    # a SpreadChoice or TumbleChoice for the primitive
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.beliefs.table import Region, RegionState, TableBelief
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.gripper import GripperGeometry
from bt_clutter.geometry.push_model import Outcome
from bt_clutter.planners.push_prediction import PushPredictor, pushes_of
from bt_clutter.primitive import PrimitiveFailure, primitive_params
from bt_clutter.primitives.choices import SpreadChoice, TumbleChoice
from bt_clutter.primitives.directions import spread_directions, tumble_direction
from bt_clutter.primitives.spread import SpreadPlan
from bt_clutter.primitives.tumble import TumblePlan

# Bricks per region whose spreads are compared (most neighbours first).
MAX_BRICKS = 4


@dataclass(frozen=True)
class Candidate:
    """One perturbation and what the model predicts it does."""

    kind: str  # "spread" | "tumble"
    choice: SpreadChoice | TumbleChoice
    plan: SpreadPlan | TumblePlan
    outcome: Outcome
    contacts: int
    thesis: bool  # the thesis' own rule would do this

    @property
    def rank(self) -> tuple[float, int, int, int]:
        return (-self.outcome.score, len(self.outcome.out_of_reach), self.contacts,
                0 if self.thesis else 1)

    def describe(self) -> str:
        o = self.outcome
        return (f"{self.choice.describe()}: {len(o.pickable)} pickable after, "
                f"{len(o.out_of_reach)} out of reach, {self.contacts} contacts")


def spread_choices(belief: TableBelief, region: Region, max_bricks: int = MAX_BRICKS,
                   include: Iterable[int] = ()) -> list[tuple[SpreadChoice, bool]]:
    """Spread candidates of a region, each flagged when it is the thesis' own: of its
    ``max_bricks`` most connected bricks, and of the bricks ``include`` names (a task's
    bricks of interest) besides."""
    ranked = sorted(belief.bricks_in(region), key=lambda b: (-b.neighbours, b.id))
    extra = set(include)
    bricks = ranked[:max_bricks] + [b for b in ranked[max_bricks:] if b.id in extra]
    points = np.asarray(region.points, float).reshape(-1, 3)
    out = []
    for n, b in enumerate(bricks):
        c = np.asarray(b.centroid, float)[:2]
        thesis = spread_directions(points, c) if n == 0 and len(points) else None
        for sx in (1, -1):
            for sy in (1, -1):
                out.append((SpreadChoice(region, b.id, (("x", sx), ("y", sy))),
                            thesis == (sx, sy)))
        for axis in ("x", "y"):
            for sign in (1, -1):
                out.append((SpreadChoice(region, b.id, ((axis, sign),)), False))
    return out


def tumble_choices(belief: TableBelief, region: Region) -> list[tuple[TumbleChoice, bool]]:
    """Tumble candidates of a piled region (both axes, both ways)."""
    if region.state != RegionState.PILED:
        return []
    bricks = belief.bricks_in(region)
    if not bricks:
        return []
    top = max(bricks, key=lambda b: (float(b.top_z), -b.id))
    points = np.asarray(region.points, float).reshape(-1, 3)
    p = np.asarray(top.centroid, float)[:2]
    thesis = tumble_direction(points, p, "x") if len(points) else None
    return [(TumbleChoice(region, axis, sign), axis == "x" and sign == thesis)
            for axis in ("x", "y") for sign in (1, -1)]


def rank_candidates(belief: TableBelief, regions: Iterable[Region], spread: Any, tumble: Any,
                    gripper: GripperGeometry, pickable: Iterable[int],
                    max_bricks: int = MAX_BRICKS, include: Iterable[int] = ()) -> list[Candidate]:
    """Every candidate perturbation of ``regions``, best first (see the module docstring);
    ``include``: bricks whose spreads are tried too (:func:`spread_choices`)."""
    include = list(include)
    predictor = PushPredictor(belief, gripper, baseline=pickable)
    out: list[Candidate] = []
    for region in regions:
        options: list[tuple[str, Any, SpreadChoice | TumbleChoice, bool]] = []
        if tumble is not None:
            options += [("tumble", tumble, c, t) for c, t in tumble_choices(belief, region)]
        if spread is not None:
            options += [("spread", spread, c, t)
                        for c, t in spread_choices(belief, region, max_bricks, include)]
        for kind, primitive, choice, thesis in options:
            try:
                # The primitive's default parameters (the tree's own go to the node that runs it).
                plan = primitive.plan(belief, choice, primitive_params(primitive))
            except PrimitiveFailure:
                continue  # e.g. a tumble of bricks merely lying on their side
            outcome, touching = predictor.predict(pushes_of(plan, gripper.fingertip_below_target))
            out.append(Candidate(kind, choice, plan, outcome, touching, thesis))
    out.sort(key=lambda c: c.rank)
    return out


def regions_without_pickable(belief: TableBelief, pickable: Iterable[int]) -> list[Region]:
    """Regions holding bricks of which none is pickable (largest first)."""
    can = set(pickable)
    out = [r for r in belief.regions
           if belief.bricks_in(r) and not any(b.id in can for b in belief.bricks_in(r))]
    return sorted(out, key=lambda r: (-len(r.brick_ids), r.id))


def reachable(robot: ArmRobot, plan: SpreadPlan | TumblePlan) -> bool:
    """Whether every pose of a push plan has an IK solution (the robot's self-knowledge)."""
    return all(robot.can_reach(pos, yaw) for pos, yaw in plan.reach_poses())
