"""The run's named random streams (bt_clutter.seeds) and what draws from them."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

import bt_clutter.perception.table as table
from bt_clutter.context import RunState
from bt_clutter.experiments import engine
from bt_clutter.experiments.engine import Job
from bt_clutter.loader import load_tree
from bt_clutter.programs.cli import main
from bt_clutter.runner import RunError, run_tree
from bt_clutter.seeds import BEFORE_STREAMS, PinError, Streams, parse_pins, stream_key
from bt_clutter.shipped import scene_path


def draws(rng: np.random.Generator, n: int = 8) -> list[int]:
    return rng.integers(0, 2**31, size=n).tolist()


def test_named_streams_do_not_depend_on_the_order_they_are_made_in():
    one, two = Streams(5), Streams(5)
    a1, b1 = draws(one.node("root/a")), draws(one.node("root/b"))
    b2, a2 = draws(two.node("root/b")), draws(two.node("root/a"))
    assert (a1, b1) == (a2, b2)
    assert a1 != b1
    # a node's stream goes on where it stopped (one generator per node)
    assert draws(one.node("root/a")) != a1


def test_seeds_and_names_give_independent_streams():
    assert draws(Streams(0).node("x")) != draws(Streams(5).node("x"))
    assert draws(Streams(0).spawn("perception")) != draws(Streams(5).spawn("perception"))
    s = Streams(3)
    children = [draws(s.perception()) for _ in range(3)]
    assert len({tuple(c) for c in children}) == 3  # one child per observation
    assert children[0] == draws(Streams(3).perception())
    # a stream is not the root (the scene generators' generator), nor its spawn children
    assert draws(Streams(3).generator("perception")) != draws(np.random.default_rng(3))
    assert stream_key("a") != stream_key("b") and stream_key("a").bit_length() == 128


def test_scene_stream_is_the_run_seed():
    assert Streams(7).scene_seed == 7
    assert Streams(7, {"scene": 2}).scene_seed == 2


def test_pins_replay_the_randomness_before_the_streams():
    s = Streams(9, BEFORE_STREAMS)
    # perception=0: every observation from a fresh default_rng(0), as the seed parameter 0 did
    assert draws(s.perception()) == draws(s.perception()) == draws(np.random.default_rng(0))
    # nodes=seed: every node from one shared default_rng(seed), in the order they draw
    legacy = np.random.default_rng(9)
    assert draws(s.node("a"), 3) + draws(s.node("b"), 3) == draws(legacy, 6)
    one = Streams(9, {"nodes": 4, "node:b": 1})
    assert draws(one.node("b")) == draws(np.random.default_rng(1))
    assert one.node("a") is one.node("c")


def test_parse_pins_checks_names_and_values():
    assert parse_pins(["perception=0", "nodes=seed", "node:root/plan=3"]) == {
        "perception": 0, "nodes": "seed", "node:root/plan": 3}
    assert parse_pins({"perception": 0}) == {"perception": 0}
    for bad in (["perceptoin=0"], ["perception"], ["perception=-1"], ["nodes=x"], ["node:=1"]):
        with pytest.raises(PinError):
            parse_pins(bad)
    with pytest.raises(RunError, match="no random stream"):
        run_tree("sort", pins={"camera": 0})


def test_node_streams_follow_the_node_path_not_the_tree_around_it(tmp_path: Path):
    """Adding a node before another does not change what the other draws."""
    def first_draws(children: str) -> list[int]:
        path = tmp_path / "t.yaml"
        path.write_text("tree: t\nroot:\n  sequence:\n    name: root\n    memory: true\n"
                        f"    children:\n{children}")
        run = RunState(streams=Streams(11))
        loaded = load_tree(path, run=run)
        run.paths = dict(loaded.paths)
        node = next(n for n in loaded.root.iterate() if n.name == "b")
        return draws(loaded.ctx.node_rng(node))

    alone = first_draws("      - probabilistic_behaviour: {name: b}\n")
    after_a = first_draws("      - probabilistic_behaviour: {name: a}\n"
                          "      - probabilistic_behaviour: {name: b}\n")
    assert alone == after_a


@pytest.fixture()
def ransac_samples(monkeypatch: pytest.MonkeyPatch) -> list[np.ndarray]:
    """Every sample set the plane RANSAC draws, in order, and the size of the cloud it
    drew from (in its last row)."""
    seen: list[np.ndarray] = []
    original = table.ransac_samples

    def record(n: int, iterations: int, rng: table.PlaneRandom) -> np.ndarray:
        idx = original(n, iterations, rng)
        seen.append(np.vstack([idx, [n, n, n]]))
        return idx

    monkeypatch.setattr(table, "ransac_samples", record)
    return seen


def _sort(seed: int, seen: list[np.ndarray], **kwargs) -> tuple[dict, list[np.ndarray]]:
    seen.clear()
    summary = run_tree("sort", scene=str(scene_path("cluttered")), seed=seed, max_ticks=60,
                       **kwargs)
    for key in ("wall_time_s", "real_time_factor"):
        summary.pop(key)
        summary["metrics"].pop(key, None)
    return summary, list(seen)


@pytest.mark.sim
def test_seed_reaches_ransac_and_the_same_seed_gives_the_same_run(ransac_samples):
    """The README's claim: every random choice, RANSAC included, is seeded from --seed."""
    a, samples_a = _sort(0, ransac_samples)
    b, samples_b = _sort(5, ransac_samples)
    again, samples_again = _sort(0, ransac_samples)
    assert samples_a and len(samples_a) == len(samples_b)
    assert not np.array_equal(samples_a[0], samples_b[0])
    assert all(np.array_equal(x, y) for x, y in zip(samples_a, samples_again, strict=True))
    assert again == a  # bit-identical summary (wall-clock fields aside)
    # pinned, every observation draws the samples the fixed seed 0 gave before the streams
    _, pinned = _sort(5, ransac_samples, pins={"perception": 0})
    n = int(pinned[0][-1, 0])
    legacy = np.random.default_rng(0).integers(0, n, size=(100, 3))
    assert np.array_equal(pinned[0][:-1], legacy)


CLOCK_TREE = """
tree: coin
world: clock
root:
  sequence:
    memory: true
    children:
      - probabilistic_behaviour: {name: coin, weights: [1, 0, 0]}
"""


def test_run_pin_option_reaches_the_summary(write_tree, tmp_path, capsys):
    out = tmp_path / "s.json"
    path = str(write_tree(CLOCK_TREE))
    assert main(["run", path, "--quiet", "--pin", "perception=0", "--pin", "nodes=seed",
                 "--json", str(out)]) == 0
    assert "pinned perception=0, nodes=seed" in capsys.readouterr().out
    assert json.loads(out.read_text())["pins"] == {"perception": 0, "nodes": "seed"}
    with pytest.raises(SystemExit) as exc:
        main(["run", path, "--pin", "perceptoin=0"])
    assert exc.value.code == 2
    assert "no random stream 'perceptoin'" in capsys.readouterr().err


def test_experiment_pins_fix_every_job_and_join_the_config(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch):
    parser = argparse.ArgumentParser()
    engine.add_arguments(parser)
    args = parser.parse_args(["--pin", "perception=0", "--pin", "nodes=seed", "--no-progress"])
    seen = {}

    def fake_sweep(experiment, jobs, out_dir, *, config, **_):
        seen.update(jobs=jobs, config=config)

    jobs = [Job("a", seed=1), Job("b", seed=2, pins={"nodes": 3})]
    monkeypatch.setattr(engine, "run_sweep", fake_sweep)
    engine.sweep_from(args, None, jobs, tmp_path, {"n": 2})
    assert seen["config"] == {"n": 2, "pins": {"perception": 0, "nodes": "seed"}}
    assert [j.pins for j in seen["jobs"]] == [{"perception": 0, "nodes": "seed"},
                                              {"perception": 0, "nodes": 3}]
    with pytest.raises(SystemExit):
        parser.parse_args(["--pin", "x=1"])
