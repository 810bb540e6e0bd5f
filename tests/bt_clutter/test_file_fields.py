"""The shared field checker: every file kind reports absurd numbers with a position."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_clutter.cooccurrence.context_file import loads_context
from bt_clutter.file_fields import EXPECTED, MUST, Fields
from bt_clutter.sim.grid_file import loads_grid
from bt_clutter.sim.scene_file import load_scene_file
from bt_clutter.sim.shelf_scene_file import load_shelf_scene
from bt_clutter.yamlsrc import SourceFileError, loads

HUGE = "9" * 401  # beyond float: float(int(HUGE)) raises OverflowError


def problems(read, text: str, tmp_path: Path) -> list[str]:
    path = tmp_path / "f.yaml"
    path.write_text(text)
    with pytest.raises(SourceFileError) as err:
        read(path)
    return [str(p) for p in err.value.problems]


def test_number_is_range_checked_before_float() -> None:
    doc = loads(f"a: {HUGE}\nb: -{HUGE}\nc: .inf\nd: .nan\ne: 1.5\n", "f.yaml")
    f = Fields(MUST)
    assert [f.number(doc.get(k), k) for k in "abcde"] == [None, None, None, None, 1.5]
    assert [str(p) for p in f.problems] == [
        "f.yaml:1:4: a must be a number, got an integer of 401 digits",
        "f.yaml:2:4: b must be a number, got an integer of 401 digits",
        "f.yaml:3:4: c must be a number, got inf",
        "f.yaml:4:4: d must be a number, got nan",
    ]


def test_positive_and_integer_ranges_in_both_wordings() -> None:
    doc = loads(f"a: 0\nb: {HUGE}\nc: 2\n", "f.yaml")
    f = Fields(EXPECTED)
    assert f.number(doc.get("a"), "a", positive=True) is None
    assert f.number(doc.get("b"), "b", positive=True) is None
    assert f.integer(doc.get("c"), "c", lo=3) is None
    assert [p.message for p in f.problems] == [
        "a: expected a positive number, got 0",
        "b: expected a positive number, got an integer of 401 digits",
        "c: expected at least 3, got 2"]
    g = Fields(MUST)
    assert g.integer(doc.get("c"), "c", hi=1) is None
    assert g.problems[0].message == "c must be at most 1, got 2"


def test_integers_too_long_to_read_are_positioned() -> None:
    with pytest.raises(SourceFileError) as err:
        loads("a: " + "1" * 5000 + "\n", "f.yaml")
    assert str(err.value) == "f.yaml:1:4: number too long (5000 characters)"


def test_every_file_kind_reports_a_huge_number(tmp_path: Path) -> None:
    scene = problems(load_scene_file,
                     f"bricks:\n  - {{size: 2x2, color: red, x: {HUGE}, y: 0.0}}\n", tmp_path)
    assert any(":2:32: x (metres) must be a number, got an integer of 401" in p for p in scene)
    shelf = problems(load_shelf_scene,
                     f"objects:\n  - {{kind: can, target: true, x: 0.5, y: 0.0, mass: {HUGE}}}\n",
                     tmp_path)
    assert any("mass (kg) must be a number, got an integer of 401 digits" in p for p in shelf)
    with pytest.raises(SourceFileError, match="rows: expected 1..16, got an integer of 401"):
        loads_grid(f"rows: {HUGE}\ncols: 2\nobjects: []\n")
    with pytest.raises(SourceFileError,
                       match="levels.high: expected a positive number, got an integer of 401"):
        loads_context(f"categories: [A]\nlevels: {{high: {HUGE}}}\n")
