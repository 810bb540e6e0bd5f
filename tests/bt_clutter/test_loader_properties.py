"""Property tests: generated and mutated tree files either load or fail cleanly."""

from __future__ import annotations

import random

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bt_clutter.loader import load_tree
from bt_clutter.yamlsrc import SourceFileError

LEAVES = ["success", "failure", "running", "dummy", "{tick_counter: {duration: 2}}",
          "{status_queue: {queue: [running, success]}}", "{wait: {seconds: 0.2}}"]
COMPOSITES = ["sequence", "selector", "parallel"]
DECORATORS = ["inverter", "retry", "timeout", "failure_is_success", "repeat", "one_shot"]


@st.composite
def trees(draw, depth: int = 0):
    kind = draw(st.sampled_from(["leaf", "composite", "decorator"] if depth < 3 else ["leaf"]))
    if kind == "leaf":
        return yaml.safe_load(draw(st.sampled_from(LEAVES)))
    if kind == "composite":
        children = draw(st.lists(trees(depth=depth + 1), min_size=1, max_size=3))
        return {draw(st.sampled_from(COMPOSITES)): {"children": children}}
    name = draw(st.sampled_from(DECORATORS))
    body = {"child": draw(trees(depth=depth + 1))}
    if name == "timeout":
        body["seconds"] = 1.0
    return {name: body}


def check(path) -> None:
    try:
        loaded = load_tree(path)
    except SourceFileError as exc:
        assert exc.problems, "an error must name at least one problem"
        for problem in exc.problems:
            assert problem.line >= 1 and problem.col >= 1 and problem.message
        return
    for _ in range(5):
        loaded.root.tick_once()


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tree=trees())
def test_generated_trees_load_and_tick(tree, write_tree):
    text = yaml.safe_dump({"tree": "gen", "root": tree}, sort_keys=False)
    load_tree(write_tree(text)).root.tick_once()


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tree=trees(), seed=st.integers(0, 2**32 - 1), edits=st.integers(1, 4))
def test_mutated_trees_load_or_fail_cleanly(tree, seed, edits, write_tree):
    text = yaml.safe_dump({"tree": "gen", "root": tree}, sort_keys=False)
    rng = random.Random(seed)
    chars = list(text)
    for _ in range(edits):
        op = rng.choice(["delete", "insert", "swap"])
        i = rng.randrange(len(chars))
        if op == "delete" and len(chars) > 1:
            del chars[i]
        elif op == "insert":
            chars.insert(i, rng.choice(" :-[]{}\t\n#&*!|>'\"xyz0"))
        else:
            j = rng.randrange(len(chars))
            chars[i], chars[j] = chars[j], chars[i]
    check(write_tree("".join(chars)))


@pytest.mark.slow
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=200))
def test_arbitrary_text_fails_cleanly_or_loads(text, write_tree):
    check(write_tree(text))
