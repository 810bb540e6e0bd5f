"""The whole pipeline on small settled pybullet scenes (thesis 2.3 states)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bt_clutter.beliefs.table import RegionState
from bt_clutter.domain.duplo import BRICK_SIZES, BrickSpec
from bt_clutter.perception.tabletop import perceive, run_pipeline, tabletop_params
from bt_clutter.registry import default_registry
from bt_clutter.sim.tabletop import TabletopWorld

pytestmark = pytest.mark.sim

H = BRICK_SIZES["2x2"][2]


def brick(size: str, color: str, x: float, y: float, level: int = 0, yaw: float = 0.0) -> BrickSpec:
    return BrickSpec(size=size, color=color, x=x, y=y, z=H / 2 + level * H, yaw=yaw)


def test_empty_table_gives_empty_belief(perceive):
    belief = perceive([])
    assert belief.empty and belief.regions == []
    assert abs(belief.table_z) < 1e-3


def test_table_plane_removed(perceive):
    belief = perceive([brick("2x2", "red", 0.5, 0.0)])
    assert abs(belief.table_z) < 1e-3
    assert belief.cloud[:, 2].min() > belief.table_z + 0.003  # no table points left
    assert len(belief.bricks) == 1


def test_two_separated_bricks_two_uncluttered_regions(perceive):
    belief = perceive([brick("2x2", "red", 0.45, -0.05), brick("2x4", "blue", 0.55, 0.08)])
    assert len(belief.regions) == 2
    assert all(r.state == RegionState.UNCLUTTERED for r in belief.regions)
    assert sorted(b.color for b in belief.bricks) == ["blue", "red"]
    assert all(b.neighbours == 0 for b in belief.bricks)
    red = next(b for b in belief.bricks if b.color == "red")
    np.testing.assert_allclose(red.centroid[:2], [0.45, -0.05], atol=0.004)
    assert abs(red.extent[2] - 0.0192) < 0.002 and abs(red.top_z - 0.0192) < 0.002
    r = belief.region(red.region)
    assert np.all(r.bbox_min[:2] <= red.centroid[:2]) and np.all(red.centroid[:2] <= r.bbox_max[:2])


def test_touching_bricks_of_different_colours_one_cluttered_region(perceive):
    w = 0.0318
    belief = perceive([brick("2x2", "red", 0.5, 0.0), brick("2x2", "green", 0.5, w + 0.0005)])
    assert len(belief.regions) == 1
    region = belief.regions[0]
    assert region.state == RegionState.CLUTTERED
    assert sorted(b.color for b in belief.bricks_in(region)) == ["green", "red"]
    assert all(b.neighbours == 1 for b in belief.bricks)


def test_brick_on_two_others_is_piled(perceive):
    w = 0.0318
    belief = perceive(
        [
            brick("2x2", "red", 0.5, -w / 2 - 0.0005),
            brick("2x2", "green", 0.5, w / 2 + 0.0005),
            brick("2x4", "yellow", 0.5, 0.0, level=1, yaw=math.pi / 2),
        ]
    )
    assert len(belief.regions) == 1
    assert belief.regions[0].state == RegionState.PILED
    top = max(belief.bricks, key=lambda b: b.top_z)
    assert top.color == "yellow" and abs(top.top_z - 2 * 0.0192) < 0.003


def test_rotated_2x4_yaw_and_sizes(perceive):
    yaw = math.radians(35)
    belief = perceive([brick("2x4", "blue", 0.5, 0.05, yaw=yaw), brick("2x2", "red", 0.5, -0.08)])
    blue = next(b for b in belief.bricks if b.color == "blue")
    red = next(b for b in belief.bricks if b.color == "red")
    err = (blue.yaw - yaw) % math.pi
    assert math.degrees(min(err, math.pi - err)) < 5
    assert blue.size == "2x4" and red.size == "2x2"
    assert abs(blue.extent[0] - 0.0636) < 0.006 and abs(blue.extent[1] - 0.0318) < 0.006
    assert blue.size_known and red.size_known  # whole top faces in view


def test_half_hidden_brick_has_no_known_size(perceive):
    """A 2x4 with a brick of another colour lying across one half shows a 2x2's worth of
    top face: whatever size perception guesses, it does not claim one."""
    belief = perceive([brick("2x4", "blue", 0.5, 0.0),
                       brick("2x2", "red", 0.5 + 0.0159, 0.0, level=1),
                       brick("2x2", "green", 0.5, -0.1)])
    blue = next(b for b in belief.bricks if b.color == "blue")
    green = next(b for b in belief.bricks if b.color == "green")
    assert not blue.size_known
    assert green.size_known and green.size == "2x2"
    # size_fill 0 trusts every call.
    trusted = perceive([brick("2x4", "blue", 0.5, 0.0),
                        brick("2x2", "red", 0.5 + 0.0159, 0.0, level=1)], size_fill=0.0)
    assert all(b.size_known for b in trusted.bricks)


@pytest.mark.parametrize("depth_noise", ["none", "kinect"])
def test_same_coloured_2x2_pair_is_two_bricks(depth_noise):
    """Two blue 2x2s 2 mm apart fill a 2x4's footprint; the colour image sees the seam
    between them (perception.seams), so they are two 2x2s, while a blue 2x4 seen whole
    stays one known 2x4. Without the seam test the pair reads as a 2x4."""
    yaw, d = 1.0, (BRICK_SIZES["2x2"][0] + 0.002) / 2
    c, s = math.cos(yaw), math.sin(yaw)
    scene = [brick("2x2", "blue", 0.5 - c * d, 0.02 - s * d, yaw=yaw),
             brick("2x2", "blue", 0.5 + c * d, 0.02 + s * d, yaw=yaw),
             brick("2x4", "blue", 0.5, -0.1, yaw=yaw)]
    with TabletopWorld(scene, depth_noise=depth_noise) as world:
        world.seed_sensor(np.random.default_rng(0))
        frame = world.observe()
    seen = run_pipeline(frame, tabletop_params(seed=0))
    pair = sorted((b.size, b.size_known) for b in seen.bricks if b.centroid[1] > -0.05)
    single = [(b.size, b.size_known) for b in seen.bricks if b.centroid[1] < -0.05]
    assert pair == [("2x2", True), ("2x2", True)] and single == [("2x4", True)]
    blind = run_pipeline(frame, tabletop_params(seed=0, seam_split=False, max_breaks=10**6))
    assert sorted(b.size for b in blind.bricks) == ["2x4", "2x4"]


@pytest.mark.parametrize(("along", "depth_noise"), [(0.008, "none"), (0.016, "none"),
                                                    (0.012, "kinect"), (0.016, "kinect")])
def test_a_2x2_beside_a_same_coloured_2x4_keeps_both_sizes(along, depth_noise):
    """A yellow 2x2 against a yellow 2x4's long side, shifted ``along`` it: three 2x2
    cells the footprint model may cover with a 2x4 across the seam and a 2x2 over the
    real 2x4's far half. The seam splits that wrong 2x4; its half beside the lone 2x2
    re-pairs with it (perception.tabletop._repair_halves), so the scene reads as what it
    is. Without the re-pairing every case here reads as three 2x2s."""
    width = BRICK_SIZES["2x4"][1]
    scene = [brick("2x4", "yellow", 0.55, 0.0),
             brick("2x2", "yellow", 0.55 - along, -(width + 0.001))]
    with TabletopWorld(scene, depth_noise=depth_noise) as world:
        world.seed_sensor(np.random.default_rng(0))
        frame = world.observe()
    seen = run_pipeline(frame, tabletop_params(seed=0))
    assert sorted((b.size, b.size_known) for b in seen.bricks) == [("2x2", True), ("2x4", True)]


def test_same_frame_same_belief():
    bricks = [
        brick("2x2", "red", 0.45, 0.0),
        brick("2x4", "green", 0.45, 0.0318 + 0.0005, yaw=0.2),
        brick("2x2", "blue", 0.6, -0.1),
    ]
    with TabletopWorld(bricks) as world:
        frame = world.observe()
    a, b = run_pipeline(frame, tabletop_params(seed=0)), run_pipeline(frame, tabletop_params(seed=0))
    assert [r.state for r in a.regions] == [r.state for r in b.regions]
    for x, y in zip(a.bricks, b.bricks, strict=True):
        assert (x.id, x.region, x.color, x.size, x.neighbours) == (
            y.id,
            y.region,
            y.color,
            y.size,
            y.neighbours,
        )
        np.testing.assert_array_equal(x.points, y.points)
        assert x.yaw == y.yaw
    assert a.table_z == b.table_z


def test_registered_with_params():
    entry = default_registry().get("perception", "tabletop")
    assert entry is not None and entry.target is perceive
    assert {"region_gap", "neighbour_gap", "pile_height", "seed"} <= set(entry.params)
    for name, prm in entry.params.items():
        assert prm.check(prm.default) is None, name


def test_unknown_parameter_rejected():
    with TabletopWorld([], settle_time=0.0) as world:
        frame = world.observe()
    try:
        perceive(frame, **tabletop_params(), regoin_gap=0.01)
    except TypeError as exc:
        assert "regoin_gap" in str(exc) and "region_gap" in str(exc)
    else:
        raise AssertionError("expected TypeError")


def test_parameters_are_filled_once_by_the_caller():
    """The pipeline merges no defaults: the loader (or tabletop_params) fills them."""
    with TabletopWorld([], settle_time=0.0) as world:
        frame = world.observe()
    with pytest.raises(TypeError, match="missing"):
        perceive(frame, region_gap=0.01)
    with pytest.raises(TypeError, match="expected a number"):
        tabletop_params(region_gap="wide")
    with pytest.raises(ValueError, match="no random stream"):
        perceive(frame, **tabletop_params())  # neither the run's stream nor a pinned seed
