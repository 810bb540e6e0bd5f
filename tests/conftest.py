"""Shared test fixtures: the blackboard is process-global, so every test starts clean;
a test that starts pybullet without the ``sim`` marker fails, so ``-m "not sim"`` (the
fast run) really leaves the simulator out."""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import py_trees
import pytest
from tree_text import clock_tree_text

pytest_plugins = ["pytester"]


SIM_GUARD_MESSAGE = ("{test} called pybullet.connect but is not marked sim: "
                     "mark it @pytest.mark.sim (or the module with pytestmark = pytest.mark.sim)")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):
    """Refuse pybullet.connect to a test not marked ``sim``, from its setup (module
    fixtures included: one that builds a world is set up for the first test using it)
    to its teardown.

    pytest.fail raises a BaseException, which ``except Exception`` in a primitive or the
    runner does not swallow; a test that passed anyway because something caught even
    that fails at teardown. Subprocesses are out of reach: mark tests that run the CLI
    or worker processes ``slow``."""
    try:
        import pybullet
    except ImportError:   # nothing to guard where pybullet is absent
        return (yield)
    if item.get_closest_marker("sim") is not None:
        return (yield)
    message = SIM_GUARD_MESSAGE.format(test=item.nodeid)
    real_connect = pybullet.connect

    def refuse_connect(*args, **kwargs):
        item.stash[SIM_CALLS] = True
        pytest.fail(message, pytrace=False)

    refuse_connect.real_connect = real_connect  # type: ignore[attr-defined]
    pybullet.connect = refuse_connect
    try:
        return (yield)
    finally:
        pybullet.connect = real_connect


SIM_CALLS = pytest.StashKey[bool]()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """Fail the teardown of a test that connected although the refusal was caught."""
    report = yield
    if report.when == "call":
        item.stash[CALL_PASSED] = report.passed
    if (report.when == "teardown" and report.passed and item.stash.get(SIM_CALLS, False)
            and item.stash.get(CALL_PASSED, False)):
        report.outcome = "failed"
        report.longrepr = SIM_GUARD_MESSAGE.format(test=item.nodeid)
    return report


CALL_PASSED = pytest.StashKey[bool]()


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def write_tree(tmp_path: Path) -> Callable[..., Path]:
    """Write a YAML file (dedented) into tmp_path and return its path."""

    def write(text: str, name: str = "tree.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path

    return write


@pytest.fixture
def clock_tree(write_tree: Callable[..., Path]) -> Callable[..., Path]:
    """Write a tree on the clock world with the scripted primitive bound to ``slot``
    (default ``work``); ``root`` is the YAML under ``root:`` (dedented)."""

    def write(root: str, slot: str = "work", name: str = "tree.yaml") -> Path:
        return write_tree(clock_tree_text(root, slot), name)

    return write
