"""categorize: oracle and cloud categorizers, latency waited on the sim clock."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.cooccurrence.context_file import default_context
from bt_clutter.cooccurrence.view import ObjectImage
from bt_clutter.params import build_params
from bt_clutter.perception.contextual import contextual_perception
from bt_clutter.primitive import FailureReason, PrimitiveFailure
from bt_clutter.primitives.categorize import (
    CategorizeCloud,
    CategorizeOracle,
    CloudCategorizer,
    CloudParams,
    OracleParams,
    median_minutes,
)
from bt_clutter.registry import default_registry
from bt_clutter.sim.contextual_grid import ContextualGridSpec, ContextualGridWorld

MODEL = default_context()
CATS = list(MODEL.categories)


def setup() -> tuple[ContextualGridWorld, object]:
    spec = ContextualGridSpec.from_layout(MODEL, ["4 . .", "5 . 2", "4 1 ."], target=(1, 0))
    w = ContextualGridWorld(spec, MODEL)
    return w, contextual_perception(w.observe(), None)


def run(prim, w, plan) -> tuple[dict, int]:
    gen = prim.execute(w.robot, plan)
    ticks = 0
    try:
        while True:
            next(gen)
            ticks += 1
    except StopIteration as done:
        return done.value, ticks


def test_registered() -> None:
    assert default_registry().get("primitive", "categorize.oracle").target is CategorizeOracle
    assert default_registry().get("primitive", "categorize.cloud").target is CategorizeCloud


def test_oracle_categorizes_in_one_tick() -> None:
    w, b = setup()
    prim = CategorizeOracle()
    out, ticks = run(prim, w, prim.plan(b, [0, 1], OracleParams()))
    assert out["categories"] == {w.objects[(0, 1)].label: "Mugs & Glasses"}
    assert ticks == 1 and w.clock.now == 0.0 and out["cost"] == 0.0
    learnt = b.with_categories(out["categories"])
    assert learnt.contextual.state.objects[w.objects[(0, 1)].label].category == 1


def test_cloud_waits_its_latency_and_charges() -> None:
    w, b = setup()
    prim = CategorizeCloud()
    plan = prim.plan(b, [[0, 0], [0, 1]], build_params(CloudParams, {"workers": 3, "accuracy": 1.0, "poll": 30.0, "seed": 2}))
    out, ticks = run(prim, w, plan)
    assert set(out["categories"].values()) == {"Breakfast Food", "Mugs & Glasses"}
    assert w.clock.now == pytest.approx(out["latency_s"]) and out["latency_s"] > 0
    assert ticks == int(np.ceil(out["latency_s"] / 30.0))
    assert out["cost"] == pytest.approx(0.06 * 3 * 2)
    assert w.metrics()["service_cost"] == pytest.approx(out["cost"])


def test_majority_vote_beats_single_noisy_workers() -> None:
    img = [ObjectImage(f"o{k}", "x", "Bowls") for k in range(400)]
    one = CloudCategorizer(workers=1, accuracy=0.6).categorize(img, CATS, np.random.default_rng(0))
    five = CloudCategorizer(workers=5, accuracy=0.6).categorize(img, CATS, np.random.default_rng(0))
    acc1 = np.mean([c == "Bowls" for c in one.categories.values()])
    acc5 = np.mean([c == "Bowls" for c in five.categories.values()])
    assert 0.5 < acc1 < 0.7 and acc5 > acc1 + 0.1
    assert all(len(v) == 5 for v in five.votes.values())


def test_latency_follows_the_reward_curve() -> None:
    assert median_minutes(0.06) < median_minutes(0.01)
    img = [ObjectImage("o", "x", "Bowls")]
    lat = [CloudCategorizer(reward=r, workers=1, sigma=0.0).categorize(
        img, CATS, np.random.default_rng(0)).latency_s for r in (0.01, 0.06)]
    assert lat == pytest.approx([60 * median_minutes(0.01), 60 * median_minutes(0.06)])
    with pytest.raises(ValueError, match="reward"):
        CloudCategorizer(reward=0.5)


def test_seeded_answers_repeat() -> None:
    outs = []
    for _ in range(2):
        w, b = setup()
        prim = CategorizeCloud()
        outs.append(run(prim, w, prim.plan(b, [0, 0], build_params(CloudParams, {"accuracy": 0.5, "seed": 9})))[0])
    assert outs[0] == outs[1]


@pytest.mark.parametrize("target,reason", [
    ([0, 2], FailureReason.NO_TARGET),  # a free cell
    ([1, 0], FailureReason.NO_TARGET),  # never seen: no known object there
    ([5, 5], FailureReason.UNREACHABLE),
    ("obj", FailureReason.NO_TARGET),
])
def test_plan_rejects(target, reason) -> None:
    _, b = setup()
    with pytest.raises(PrimitiveFailure) as err:
        CategorizeOracle().plan(b, target, OracleParams())
    assert err.value.reason == reason


def test_already_categorized_is_rejected() -> None:
    w, b = setup()
    b = b.with_categories({w.objects[(0, 1)].label: "Mugs & Glasses"})
    with pytest.raises(PrimitiveFailure, match="already categorized"):
        CategorizeOracle().plan(b, [0, 1], OracleParams())
