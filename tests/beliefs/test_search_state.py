"""The search state: visibility, original contents as evidence, moves, the held object."""

from __future__ import annotations

import numpy as np
import pytest

from bt_clutter.beliefs.search_state import CellStatus, SearchState


def first_view() -> SearchState:
    """3x3, seen from the front (row 0): column 0 blocked at row 0, column 1 at
    row 1, column 2 free up to an object at row 2."""
    s = SearchState.empty(3, 3, target_category=2)
    return s.observed(free=[(0, 1), (0, 2), (1, 2)],
                      objects={(0, 0): "obj0", (1, 1): "obj1", (2, 2): "obj2"})


def test_visibility_and_reveal_order() -> None:
    s = first_view()
    assert s.visible_objects() == [0, 4, 8]
    assert s.visible_free() == [1, 2, 5]
    assert s.unseen_cells() == [3, 6, 7]
    assert s.reveal_order(0) == [3, 6] and s.reveal_order(4) == [7] and s.reveal_order(8) == []


def test_evidence_is_about_original_contents() -> None:
    s = first_view().with_category("obj1", 3)
    e = s.evidence()
    assert e.known == {1: 0, 2: 0, 5: 0, 4: 3}
    assert e.occupied == frozenset({0, 8})
    # relocating obj0 onto a free cell changes nothing about the originals
    moved = s.relocated(0, 5)
    assert moved.evidence() == e
    assert moved.objects["obj0"].origin == 0 and moved.objects["obj0"].cell == 5


def test_observed_moves_hold_and_replace() -> None:
    s = first_view()
    # the robot moved obj0 to (1, 2); the view now sees behind (0, 0)
    s2 = s.observed(free=[(0, 0), (1, 0), (0, 1), (0, 2)], objects={(2, 0): "obj3",
                    (1, 1): "obj1", (1, 2): "obj0"}, moved=[((0, 0), (1, 2))])
    assert s2.objects["obj0"].cell == 5 and s2.objects["obj0"].origin == 0
    assert s2.original[3] == 0 and s2.original[6] == 1  # first sightings
    assert s2.status[8] == CellStatus.OCCUPIED  # obj2 is hidden now, still known there
    # remove obj1 into the gripper: its cell is seen free, the view says what is held
    s3 = s2.observed(free=[(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (0, 2)],
                     objects={(2, 0): "obj3", (1, 2): "obj0"}, held="obj1")
    assert s3.held == "obj1" and s3.objects["obj1"].cell is None
    assert s3.original[4] == 1  # obj1's original cell stays occupied in the evidence
    s4 = s3.observed(free=[(1, 0), (0, 1), (1, 1), (2, 1), (0, 2)],
                     objects={(0, 0): "obj1", (1, 2): "obj0"}, held=None)
    assert s4.held is None and s4.objects["obj1"].cell == 0


def test_simulated_moves() -> None:
    s = first_view()
    r = s.removed(0)
    assert r.held == "obj0" and r.status[0] == CellStatus.FREE and r.visible_objects() == [4, 8]
    with pytest.raises(ValueError, match="already holding"):
        r.removed(4)
    back = r.replaced(1)
    assert back.held is None and back.objects["obj0"].cell == 1
    assert np.array_equal(s.status, first_view().status)  # states are immutable


def test_target_and_render() -> None:
    s = first_view()
    assert not s.target_visible
    s2 = s.observed(free=[], objects={(1, 0): "target"})
    assert s2.target_visible and s2.target_cell == 3
    assert s.with_category("obj2", 4).render().splitlines()[0] == "? ? 4"


def test_a_free_cell_behind_an_object_is_not_visible() -> None:
    """Column 2 was seen free to obj2; an object put into its front cell hides the cell
    behind it again: not a destination, not visible."""
    s = first_view().relocated(0, 2)
    assert s.status[5] == CellStatus.FREE and not s.is_visible(5)
    assert s.visible_free() == [0, 1] and 5 not in s.destinations()
