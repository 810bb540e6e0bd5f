"""Shared test fixtures: the blackboard is process-global, so every test starts clean."""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import py_trees
import pytest
from tree_text import clock_tree_text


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
