"""Scoring regions by how likely they hide a described brick (geometry.hiding)."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import make_brick

from bt_clutter.beliefs.table import Region, RegionState, TableBelief
from bt_clutter.domain.duplo import BRICK_HEIGHT, BRICK_SIZES
from bt_clutter.geometry.hiding import hidden_volume, hiding_scores, region_score


def two_regions(pile_colors=("blue", "green"), lone=("yellow", "2x2")):
    """Region 0: a two-layer pile (a 2x4 on a 2x4); region 1: one brick, 20 cm away."""
    bottom = make_brick(0, "2x4", 0.45, 0.0, color=pile_colors[0], region=0)
    top = make_brick(1, "2x4", 0.45, 0.0, color=pile_colors[1], level=1, region=0)
    single = make_brick(2, lone[1], 0.45, 0.20, color=lone[0], region=1)
    regions = []
    for rid, bricks in ((0, [bottom, top]), (1, [single])):
        pts = np.concatenate([b.points for b in bricks])
        state = RegionState.PILED if rid == 0 else RegionState.UNCLUTTERED
        regions.append(Region(rid, state, [b.id for b in bricks], pts.min(0), pts.max(0), pts))
    cloud = np.concatenate([r.points for r in regions])
    return TableBelief(0.0, 0.0, [bottom, top, single], regions, cloud)


def test_hidden_volume_is_what_lies_under_the_surface_below_one_layer():
    one_layer = make_brick(0, "2x4", 0.4, 0.0).points
    assert hidden_volume(one_layer, 0.0) == pytest.approx(0.0, abs=1e-9)
    # Only the top face of a 2x4 resting on another: one brick's volume lies unseen under it.
    two_layers = make_brick(0, "2x4", 0.4, 0.0, level=1).points
    length, width, _ = BRICK_SIZES["2x4"]
    assert hidden_volume(two_layers, 0.0) == pytest.approx(length * width * BRICK_HEIGHT,
                                                           rel=0.25)
    assert hidden_volume(np.zeros((0, 3)), 0.0) == 0.0


def test_a_pile_may_hide_the_brick_a_lone_brick_of_another_colour_cannot():
    belief = two_regions()
    scores = hiding_scores(belief, "red", "2x4")
    assert [s.region for s in scores] == [0]  # region 1 scores 0: left out
    assert scores[0].matches == 0 and scores[0].colour == 0
    assert 0.75 < scores[0].hidden_bricks < 1.25  # room for about one 2x4 under the top one


def test_bricks_of_the_colour_draw_the_search_even_without_hidden_volume():
    # The lone brick is a red 2x2: perhaps the red 2x4 half seen.
    belief = two_regions(lone=("red", "2x2"))
    lone = region_score(belief, belief.regions[1], "red", "2x4")
    assert lone.colour == 1 and lone.hidden_bricks == pytest.approx(0.0, abs=1e-9)
    # A covered red 2x4 seen in a region outweighs the hidden volume of a pile.
    belief = two_regions(pile_colors=("blue", "green"), lone=("red", "2x4"))
    first = hiding_scores(belief, "red", "2x4", pickable_ids=[])[0]
    assert first.region == 1 and first.matches == 1
    # ... unless it is pickable: then it is no hiding place, only the pile is.
    assert [s.region for s in hiding_scores(belief, "red", "2x4", pickable_ids=[2])] == [0]


def test_weights_choose_what_counts():
    belief = two_regions(lone=("red", "2x2"))
    only_colour = hiding_scores(belief, "red", "2x4", hidden_weight=0.0)
    assert [s.region for s in only_colour] == [1]
    assert hiding_scores(belief, "red", "2x4", hidden_weight=0.0, colour_weight=0.0) == []
