"""Shared test fixtures: the blackboard is process-global, so every test starts clean;
a test that starts pybullet without the ``sim`` marker fails, so ``-m "not sim"`` (the
fast run) really leaves the simulator out."""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import py_trees
import pytest

pytest_plugins = ["pytester"]


SIM_GUARD_MESSAGE = ("{test} called pybullet.connect but is not marked sim: "
                     "mark it @pytest.mark.sim (or the module with pytestmark = pytest.mark.sim)")


@pytest.fixture(autouse=True)
def sim_marker_guard(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch):
    """Fail a test that connects to pybullet without the ``sim`` marker.

    pytest.fail raises a BaseException, which ``except Exception`` in a primitive or the
    runner does not swallow; the teardown check fails a test that passed anyway because
    something caught even that. Subprocesses are out of reach: mark tests that run the CLI ``slow``."""
    try:
        import pybullet
    except ImportError:   # nothing to guard where pybullet is absent
        pybullet = None
    if pybullet is None or request.node.get_closest_marker("sim") is not None:
        yield
        return

    calls: list[str] = []
    message = SIM_GUARD_MESSAGE.format(test=request.node.nodeid)

    def refuse_connect(*args, **kwargs):
        calls.append(message)
        pytest.fail(message, pytrace=False)

    refuse_connect.real_connect = pybullet.connect  # type: ignore[attr-defined]
    monkeypatch.setattr(pybullet, "connect", refuse_connect)
    yield
    call = getattr(request.node, "report_call", None)
    if calls and call is not None and call.passed:
        pytest.fail(message, pytrace=False)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """Keep the call phase's report on the item, for the guard's teardown check."""
    report = yield
    if report.when == "call":
        item.report_call = report  # type: ignore[attr-defined]
    return report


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
        body = textwrap.indent(textwrap.dedent(root).strip("\n"), "  ")
        return write_tree(f"tree: t\nworld: clock\nprimitives: {{{slot}: testing.scripted}}\n"
                          f"root:\n{body}\n", name)

    return write
