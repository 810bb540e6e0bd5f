"""``categorize``: ask a categorizer which category visible objects belong to (thesis 4.4, 4.7.2).

The target is one cell ``[row, col]`` or a list of them (contextual-MC asks for
every visible object at once). ``plan`` checks on the belief that each cell
holds a visible object of unknown category and notes the context's category
names; ``execute`` photographs the objects (``robot.photograph(label)``),
hands the pictures to the categorizer, waits its latency on the simulated
clock (``robot.wait_for_service(seconds, cost)``, ``poll`` seconds per tick)
and returns ``{"categories": {label: category}, "latency_s", "cost", "votes"}``
for the tree to learn (node ``learn_categories``).

Behind the primitive, a :class:`Categorizer`:

* :class:`PerfectOracle` (``categorize.oracle``, the thesis' assumption in
  4.4-4.5): always right, no latency, no fee;
* :class:`CloudCategorizer` (``categorize.cloud``, appendix 4.7.2): each
  object becomes ``workers`` human-intelligence tasks paid ``reward`` dollars
  each, posted at once; every worker answers correctly with probability
  ``accuracy`` (else a uniformly random other category) after a log-normal
  response time whose median depends on the reward; the answer is the
  majority vote (ties: the earliest answer among the tied), available when the
  last worker has answered. Cost = reward x tasks x (1 + commission).

Response-time medians. The thesis' Fig. 4.9 plots 5 response times per reward
($0.01..$0.08, axis 0-18 minutes) and says the median "roughly goes down as
the reward is increased", lowest at $0.06. Its points are not in the text we
have, so :data:`MEDIAN_MINUTES` is an assumed curve with that shape, not data.

    >>> from bt_clutter.cooccurrence.view import ObjectImage
    >>> imgs = [ObjectImage("obj1", "red mug", "Mugs & Glasses")]
    >>> r = CloudCategorizer(workers=3, accuracy=1.0).categorize(imgs, ["Mugs & Glasses", "Bowls"],
    ...                                                     np.random.default_rng(0))
    >>> r.categories, round(r.cost, 2), r.latency_s > 0
    ({'obj1': 'Mugs & Glasses'}, 0.18, True)
"""

from __future__ import annotations

import math
import zlib
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np

from bt_clutter.beliefs.contextual import as_contextual
from bt_clutter.cooccurrence.view import ObjectImage
from bt_clutter.params import group, param
from bt_clutter.primitive import Execution, FailureReason, Plan, PrimitiveFailure
from bt_clutter.primitives._search import check_visible_object, parse_cell, search_state
from bt_clutter.registry import register_primitive

# Assumed median MTurk response time (minutes) per reward ($), shaped after Fig. 4.9.
MEDIAN_MINUTES: dict[float, float] = {0.01: 9.0, 0.02: 7.5, 0.03: 6.5, 0.04: 5.5, 0.05: 4.5,
                                      0.06: 3.0, 0.07: 3.5, 0.08: 3.5}
REWARDS: tuple[float, ...] = tuple(MEDIAN_MINUTES)


@dataclass(frozen=True)
class CategorizerReply:
    categories: dict[str, str]  # label -> category
    latency_s: float
    cost: float
    votes: dict[str, list[str]] = field(default_factory=dict)  # label -> every worker's answer


class Categorizer(Protocol):
    def categorize(self, images: Sequence[ObjectImage], categories: Sequence[str],
                   rng: np.random.Generator) -> CategorizerReply: ...


@dataclass(frozen=True)
class PerfectOracle:
    """The thesis' perfect categorizer: right every time, at once, free."""

    latency_s: float = 0.0

    def categorize(self, images: Sequence[ObjectImage], categories: Sequence[str],
                   rng: np.random.Generator) -> CategorizerReply:
        return CategorizerReply({im.label: im.category for im in images}, self.latency_s, 0.0,
                                {im.label: [im.category] for im in images})


def median_minutes(reward: float) -> float:
    """The assumed median response time at ``reward`` (linear between the table's rewards)."""
    xs = np.array(REWARDS)
    ys = np.array([MEDIAN_MINUTES[x] for x in REWARDS])
    return float(np.interp(reward, xs, ys))


@dataclass(frozen=True)
class CloudCategorizer:
    """Crowd categorization (appendix 4.7.2): noisy workers, majority vote, latency, fees."""

    reward: float = 0.06
    workers: int = 3
    accuracy: float = 0.95
    sigma: float = 0.6  # spread of log response time (Fig. 4.9's scatter)
    commission: float = 0.0  # the platform's fee on top of rewards (MTurk: 0.2 today)

    def __post_init__(self) -> None:
        if not REWARDS[0] <= self.reward <= REWARDS[-1]:
            raise ValueError(f"reward must be within ${REWARDS[0]}..${REWARDS[-1]} (Fig. 4.9)")
        if self.workers < 1:
            raise ValueError("workers must be at least 1")
        if not 0.0 <= self.accuracy <= 1.0:
            raise ValueError("accuracy must be in [0, 1]")

    def categorize(self, images: Sequence[ObjectImage], categories: Sequence[str],
                   rng: np.random.Generator) -> CategorizerReply:
        median_s = 60.0 * median_minutes(self.reward)
        answers: dict[str, str] = {}
        votes: dict[str, list[str]] = {}
        latency = 0.0
        for im in images:
            times = median_s * np.exp(self.sigma * rng.standard_normal(self.workers))
            said: list[str] = []
            others = [c for c in categories if c != im.category]
            for _ in range(self.workers):
                if rng.random() < self.accuracy or not others:
                    said.append(im.category)
                else:
                    said.append(others[int(rng.integers(len(others)))])
            order = np.argsort(times, kind="stable")
            said = [said[k] for k in order]  # in the order the answers arrive
            counts = Counter(said)
            top = max(counts.values())
            answers[im.label] = next(s for s in said if counts[s] == top)
            votes[im.label] = said
            latency = max(latency, float(times.max()))
        cost = self.reward * self.workers * len(images) * (1.0 + self.commission)
        return CategorizerReply(answers, latency, cost, votes)


@dataclass(frozen=True)
class WaitParams:
    """How a categorize primitive waits for its categorizer."""

    poll: float = param(30.0, doc="simulated seconds per tick while waiting", unit="s")
    seed: int = param(0, doc="seed of the categorizer's randomness")


@dataclass(frozen=True)
class OracleParams:
    """Parameters of ``categorize.oracle``."""

    latency: float = param(0.0, doc="simulated seconds an answer takes", unit="s")
    wait: WaitParams = group(WaitParams)


@dataclass(frozen=True)
class CloudParams:
    """Parameters of ``categorize.cloud`` (see :class:`CloudCategorizer`)."""

    reward: float = param(0.06, doc="dollars per task ($0.01..$0.08, Fig. 4.9)", unit="$")
    workers: int = param(3, doc="workers per object (majority vote)")
    accuracy: float = param(0.95, doc="probability a worker answers right")
    sigma: float = param(0.6, doc="spread of the log response time")
    commission: float = param(0.0, doc="platform fee as a fraction of the rewards")
    wait: WaitParams = group(WaitParams)


@dataclass(kw_only=True)
class CategorizePlan(Plan):
    """Which visible objects to photograph, and the categorizer to ask."""

    labels: list[str]
    categories: list[str]  # the context's category names
    categorizer: Categorizer
    where: dict[str, list[float]]  # label -> (x, y) where perception saw it (the shelf)
    wait: WaitParams


class _Categorize:
    """The categorize primitive around a categorizer built from its params."""
    targets: ClassVar[tuple[str, ...]] = ("action", "cell")

    name: ClassVar[str] = "categorize"

    def __init__(self) -> None:
        self.requests = 0

    def categorizer(self, params: Any) -> Categorizer:  # pragma: no cover - subclasses
        raise NotImplementedError

    def plan(self, belief: Any, target: Any, params: OracleParams | CloudParams
             ) -> CategorizePlan:
        state = search_state(belief, self.name)
        contextual = as_contextual(belief)
        if target is None:
            raise PrimitiveFailure(FailureReason.NO_TARGET, "no object to categorize")
        items = target if (isinstance(target, list | tuple) and target
                           and isinstance(target[0], list | tuple)) else [target]
        labels = []
        for item in items:
            cell = parse_cell(item)
            label = check_visible_object(state, cell)
            if state.objects[label].category is not None:
                raise PrimitiveFailure(FailureReason.NO_TARGET,
                                       f"object at {list(cell)} is already categorized")
            labels.append(label)
        categories = list(contextual.model.categories) if contextual is not None else []
        # On the shelf (issue 13) the camera shows the object where perception saw it.
        boxes = getattr(belief, "boxes", None)
        where = {lab: [float(v) for v in boxes[lab].center[:2]] for lab in labels
                 if isinstance(boxes, Mapping) and lab in boxes}
        return CategorizePlan(self.name, [list(parse_cell(i)) for i in items], labels=labels,
                              categories=categories, categorizer=self.categorizer(params),
                              where=where, wait=params.wait)

    def execute(self, robot: Any, plan: CategorizePlan) -> Execution:
        if robot is None:
            raise PrimitiveFailure(FailureReason.ERROR, "no robot")
        where = plan.where
        images = [robot.photograph(label, where[label]) if label in where
                  else robot.photograph(label) for label in plan.labels]
        key = zlib.crc32(",".join(plan.labels).encode())
        rng = np.random.default_rng([plan.wait.seed, key, self.requests])
        self.requests += 1
        reply = plan.categorizer.categorize(images, plan.categories, rng)
        poll = max(plan.wait.poll, 1e-9)
        waited = 0.0
        ticks = max(1, math.ceil(reply.latency_s / poll))
        for k in range(ticks):
            dt = reply.latency_s - waited if k == ticks - 1 else poll
            robot.wait_for_service(dt, reply.cost if k == 0 else 0.0)
            waited += dt
            yield
        return {"categories": dict(reply.categories), "latency_s": reply.latency_s,
                "cost": reply.cost, "votes": reply.votes}


@register_primitive("categorize.oracle", params=OracleParams,
                    doc="Categorize visible objects with a perfect oracle.")
class CategorizeOracle(_Categorize):
    """Thesis 4.4's perfect categorizer (the default ``categorize`` slot)."""

    name: ClassVar[str] = "categorize.oracle"

    def categorizer(self, params: OracleParams) -> Categorizer:
        return PerfectOracle(params.latency)


@register_primitive("categorize.cloud", params=CloudParams,
                    doc="Categorize visible objects with crowd workers (latency, fees, votes).")
class CategorizeCloud(_Categorize):
    """Appendix 4.7.2's cloud categorization (see :class:`CloudCategorizer`)."""

    name: ClassVar[str] = "categorize.cloud"

    def categorizer(self, params: CloudParams) -> Categorizer:
        try:
            return CloudCategorizer(params.reward, params.workers, params.accuracy,
                                    params.sigma, params.commission)
        except ValueError as exc:
            raise PrimitiveFailure(FailureReason.ERROR, str(exc)) from None
