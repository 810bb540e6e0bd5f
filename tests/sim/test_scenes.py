"""Scene generators: density on target, exact non-overlap, piles resting on bricks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bt_clutter.domain.duplo import BrickSpec
from bt_clutter.domain.tabletop import SCENE_CENTER_XY, SCENE_MAX_HALF_EXTENTS
from bt_clutter.sim import scene_geometry, scenes

H = scenes.BRICK_HEIGHT


def brick(x: float, y: float, yaw_deg: float = 0.0, size: str = "2x2", z: float = H / 2) -> BrickSpec:
    return BrickSpec(size, "red", x, y, z, math.radians(yaw_deg))


def inside_scene_area(bricks: list[BrickSpec]) -> bool:
    xmin, ymin, xmax, ymax = scene_geometry.bounding_box(bricks)
    cx, cy = SCENE_CENTER_XY
    hx, hy = SCENE_MAX_HALF_EXTENTS
    eps = 1e-9
    return (xmin >= cx - hx - eps and xmax <= cx + hx + eps
            and ymin >= cy - hy - eps and ymax <= cy + hy + eps)


def assert_piles_supported(bricks: list[BrickSpec]) -> None:
    for b in bricks:
        lv = scene_geometry.level(b)
        assert abs(b.z - (lv + 0.5) * H) < 1e-9
        if lv == 0:
            continue
        below = [o for o in bricks if scene_geometry.level(o) == lv - 1]
        assert scene_geometry.support_fraction(b, below) >= scene_geometry.MIN_SUPPORT - 1e-9
        # the centre of mass is over a brick below
        centre = BrickSpec("2x2", "red", b.x, b.y, b.z, 0.0)
        assert any(scene_geometry.support_fraction(centre, [o], samples=1) == 1.0 for o in below)


# --------------------------------------------------------------------------- geometry


def test_gap_of_axis_aligned_neighbours_is_their_distance() -> None:
    a, b = brick(0.0, 0.0), brick(0.0318 + 0.002, 0.0)
    assert scene_geometry.footprint_gap(a, b) == pytest.approx(0.002)
    assert not scene_geometry.overlaps(a, b)
    assert scene_geometry.overlaps(a, b, clearance=0.003)


def test_rotated_square_overlap_found_by_separating_axes() -> None:
    a = brick(0.0, 0.0)
    # a 45-degree square whose corner pokes into ``a`` although the centres are far apart
    r45 = 0.0159 * math.sqrt(2.0)  # centre-to-corner of the rotated square
    poke = brick(0.0159 + r45 - 0.003, 0.0, yaw_deg=45)
    assert scene_geometry.overlaps(a, poke)
    clear = brick(0.0159 + r45 + 0.001, 0.0, yaw_deg=45)
    assert not scene_geometry.overlaps(a, clear)
    assert scene_geometry.footprint_gap(a, clear) == pytest.approx(0.001, abs=1e-9)


def test_stacked_bricks_do_not_overlap_but_sunk_ones_do() -> None:
    base = brick(0.5, 0.0, size="2x4")
    assert not scene_geometry.overlaps(base, brick(0.5, 0.0, z=1.5 * H))
    assert scene_geometry.overlaps(base, brick(0.5, 0.0, z=1.0 * H))


def test_occupancy_density_of_two_bricks_is_n_over_bounding_box_area() -> None:
    bricks = [brick(0.0, 0.0), brick(0.1, 0.05)]
    area = (0.1 + 0.0318) * (0.05 + 0.0318)
    assert scene_geometry.occupancy_density(bricks) == pytest.approx(2 / area)


# --------------------------------------------------------------------------- generator


@pytest.mark.slow
@pytest.mark.parametrize("density,piled", [(276.5, 0), (526.3, 2), (857.1, 4)])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_thesis_densities_are_hit(density: float, piled: int, seed: int) -> None:
    bricks = scenes.generate_scene(n_bricks=18, density=density, piled=piled, seed=seed)
    assert len(bricks) == 18
    assert scene_geometry.occupancy_density(bricks) == pytest.approx(density, rel=0.05)
    assert scene_geometry.piled_count(bricks) >= piled
    assert scene_geometry.validate_bricks(bricks, clearance=scene_geometry.CLEARANCE * 0.999) == []
    assert inside_scene_area(bricks)
    assert_piles_supported(bricks)


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(n=st.integers(6, 22), density=st.floats(250.0, 600.0), seed=st.integers(0, 2**31),
       yaw=st.sampled_from(scenes.YAW_MODES), piled=st.integers(0, 3))
def test_generated_scenes_never_overlap(n: int, density: float, seed: int, yaw: str,
                                        piled: int) -> None:
    bricks = scenes.generate_scene(n_bricks=n, density=density, piled=piled, seed=seed, yaw=yaw)
    for i, a in enumerate(bricks):
        for b in bricks[i + 1:]:
            assert not scene_geometry.overlaps(a, b, clearance=scene_geometry.CLEARANCE * 0.999)
    assert scene_geometry.occupancy_density(bricks) == pytest.approx(density, rel=0.05)
    assert inside_scene_area(bricks)
    assert_piles_supported(bricks)
    if yaw == "aligned":
        # table bricks: 0 or 90 degrees exactly; piled ones follow their base's axes
        for b in bricks:
            assert abs(math.remainder(b.yaw, math.pi / 2)) < 1e-9


@pytest.mark.slow
def test_generation_is_deterministic_and_seed_dependent() -> None:
    a = scenes.generate_scene(seed=5)
    assert a == scenes.generate_scene(seed=5)
    assert a != scenes.generate_scene(seed=6)


def test_colours_and_sizes_are_balanced_and_restricted() -> None:
    bricks = scenes.generate_scene(n_bricks=12, density=300, piled=0, seed=1,
                                   colors=["red", "blue"], sizes=["2x2"])
    assert {b.size for b in bricks} == {"2x2"}
    assert sorted(b.color for b in bricks).count("red") == 6


def test_default_scene_is_a_cluttered_mixed_scene_with_a_pile() -> None:
    bricks = scenes.default_scene()
    assert len(bricks) == 18
    assert scene_geometry.occupancy_density(bricks) == pytest.approx(526.3, rel=0.05)
    assert 2 <= scene_geometry.piled_count(bricks) <= 6
    assert {b.size for b in bricks} == {"2x2", "2x4"}
    assert len({b.color for b in bricks}) == 4


@pytest.mark.parametrize("kwargs,match", [
    ({"n_bricks": 60, "density": 100.0}, "reachable scene area"),
    ({"colors": ["purple"]}, "unknown color 'purple'"),
    ({"yaw": "diagonal"}, "yaw must be one of"),
    ({"n_bricks": 5, "piled": 4}, "piled must be between"),
])
def test_impossible_requests_raise(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        scenes.generate_scene(**kwargs)


# --------------------------------------------------------------------------- pathological


def test_pathological_scene_is_tight_and_level() -> None:
    bricks = scenes.pathological_scene(n_bricks=18, seed=0)
    assert len(bricks) == 18
    assert {b.z for b in bricks} == {H / 2}
    assert all(b.yaw == 0.0 for b in bricks)
    assert scene_geometry.validate_bricks(bricks, clearance=0.001) == []
    nearest = [min(scene_geometry.footprint_gap(a, b) for b in bricks if b is not a) for a in bricks]
    assert np.allclose(nearest, scenes.PATHOLOGICAL_GAP, atol=1e-9)
    assert inside_scene_area(bricks)
    # tightly packed: the bricks cover most of their bounding box
    xmin, ymin, xmax, ymax = scene_geometry.bounding_box(bricks)
    covered = sum(scenes.BRICK_SIZES[b.size][0] * scenes.BRICK_SIZES[b.size][1] for b in bricks)
    assert covered / ((xmax - xmin) * (ymax - ymin)) > 0.8


def test_validate_reports_floating_and_off_table_bricks() -> None:
    bricks = [brick(0.5, 0.0), brick(0.5, 0.2, z=2.5 * H), brick(2.0, 0.0)]
    messages = [p.message for p in scene_geometry.validate_bricks(bricks)]
    assert any("brick 1 floats" in m for m in messages)
    assert any("brick 2" in m and "off the table" in m for m in messages)
