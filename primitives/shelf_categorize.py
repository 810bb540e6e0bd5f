"""``shelf_contextual.categorize``: tell a visible shelf object's category from what the camera sees of it.

The physical counterpart of issue 10's categorizers (``categorize.oracle``,
``categorize.cloud``), behind the same slot and with the same target (a cell
``[row, col]`` or a list of cells: contextual-MC categorizes every visible
object at once) and outcome (``{"categories": {label: category}, "latency_s",
"cost", "votes"}``, learnt by the tree's ``learn_categories``).

It classifies each object's perceived cluster
(:class:`~bt_clutter.beliefs.contextual_shelf.ObjectFeatures`: mean colour,
width, height, roundness of the front profile) against what each category
looks like (:data:`bt_clutter.domain.category_looks.LOOKS`, known a priori as
the target's look is): :func:`classify` scores every category by a sum of
squared, scaled differences — colour against the nearer of the category's two
colours as the camera renders them (:data:`SHADING` times the paint), width
and height against the nominal size, roundness against the shape's (a
cylinder's front bulges about a third of its diameter's worth... see
:func:`expected_roundness`) — and takes the best. It is wrong sometimes
(shading, partial views, two categories of one colour and similar size): its
confusion matrix is measured on rendered scenes by
``bt-clutter bench shelf-categorizer`` (README, "Contextual search on the shelf").

Classifying costs no motion: ``execute`` holds the arm for ``latency``
simulated seconds (the classifier's compute) and returns.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from bt_clutter.beliefs.contextual_shelf import ObjectFeatures
from bt_clutter.contracts import ArmRobot
from bt_clutter.domain.category_looks import LOOKS, CategoryLook
from bt_clutter.domain.shelf import SHELF_COLORS
from bt_clutter.params import param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._common import ArmPrimitive
from bt_clutter.primitives._search import check_visible_object, parse_cell
from bt_clutter.primitives.contextual_shelf import require_contextual_shelf
from bt_clutter.registry import register_primitive

# The head camera renders a painted face at about this fraction of its paint's RGB (the
# shelf's light; measured on rendered front faces: 0.70-0.78).
SHADING = 0.75
# Scales of the differences a score adds up (one unit each): colour (RGB distance), width,
# height (m) and roundness (m).
COLOR_SCALE = 0.08
WIDTH_SCALE = 0.006
HEIGHT_SCALE = 0.012
ROUNDNESS_SCALE = 0.004


def expected_roundness(look: CategoryLook) -> float:
    """How far the front profile of an object of this look bulges in front of its chord:
    a cylinder's visible arc (without its grazing edges) about a sixth of its diameter;
    a box's face is flat."""
    return look.size[0] / 6.0 if look.shape == "cylinder" else 0.0


def scores(features: ObjectFeatures, categories: Sequence[str],
           looks: Mapping[str, CategoryLook] = LOOKS) -> dict[str, float]:
    """Per category, the summed squared scaled differences (lower is likelier)."""
    color = np.asarray(features.color)
    out = {}
    for name in categories:
        look = looks.get(name)
        if look is None:
            out[name] = float("inf")
            continue
        d_color = min(float(np.linalg.norm(color - SHADING * np.asarray(SHELF_COLORS[c])))
                      for c in look.colors)
        out[name] = ((d_color / COLOR_SCALE) ** 2
                     + ((features.width - look.size[1]) / WIDTH_SCALE) ** 2
                     + ((features.height - look.size[2]) / HEIGHT_SCALE) ** 2
                     + ((features.roundness - expected_roundness(look)) / ROUNDNESS_SCALE) ** 2)
    return out


def classify(features: ObjectFeatures, categories: Sequence[str],
             looks: Mapping[str, CategoryLook] = LOOKS) -> str:
    """The category whose look fits the perceived object best."""
    s = scores(features, categories, looks)
    return min(categories, key=lambda c: (s[c], categories.index(c)))


@dataclass(frozen=True)
class ShelfCategorizeParams:
    """Parameters of ``shelf_contextual.categorize``."""

    latency: float = param(0.2, doc="simulated seconds the classification takes", unit="s")


@dataclass(kw_only=True)
class ShelfCategorizePlan(Plan):
    """The categories perception's look gives the objects (decided when planning)."""

    categories: dict[str, str]  # label -> category
    votes: dict[str, list[str]]
    latency: float


@register_primitive("shelf_contextual.categorize", params=ShelfCategorizeParams,
                    aliases=("shelf.categorize",),
                    doc="Categorize visible shelf objects from their perceived colour, size, shape.")
class ShelfCategorize(ArmPrimitive):
    targets = ("action", "cell")
    def plan(self, belief: Any, target: Any, params: ShelfCategorizeParams) -> ShelfCategorizePlan:
        b = require_contextual_shelf(belief, "shelf_contextual.categorize")
        state = b.state
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object to categorize")
        items = target if (isinstance(target, list | tuple) and target
                           and isinstance(target[0], list | tuple)) else [target]
        categories = list(b.contextual.model.categories)
        answers: dict[str, str] = {}
        votes: dict[str, list[str]] = {}
        for item in items:
            label = check_visible_object(state, parse_cell(item))
            if state.objects[label].category is not None:
                raise PrimitiveFailure(FailureReason.NO_TARGET,
                                       f"object at {list(parse_cell(item))} is already categorized")
            if label not in b.tracks:
                raise PrimitiveFailure(FailureReason.NO_TARGET, f"object {label} was not perceived")
            answers[label] = classify(b.features(label), categories)
            votes[label] = [answers[label]]
        return ShelfCategorizePlan("shelf_contextual.categorize",
                                   [list(parse_cell(i)) for i in items], categories=answers,
                                   votes=votes, latency=params.latency)

    def execute(self, robot: ArmRobot, plan: ShelfCategorizePlan) -> Execution:
        if robot is None:
            raise PrimitiveFailure(FailureReason.ERROR, "no robot")
        yield from robot.wait(plan.latency)
        return {"categories": dict(plan.categories), "latency_s": plan.latency,
                "cost": 0.0, "votes": dict(plan.votes)}
