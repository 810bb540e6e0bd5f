"""Grid world: visibility rule, moves, generator, metrics."""

from __future__ import annotations

import pytest

from bt_clutter.primitive import PrimitiveFailure
from bt_clutter.recording import NullRecorder
from bt_clutter.sim.grid_file import GridSpec
from bt_clutter.sim.grid_world import GridWorld, generate_grid, make_grid


def _world() -> GridWorld:
    # back row first: ". o" / "o ." / ". o"  -> objects (0,1), (1,0), (2,1)
    return GridWorld(GridSpec(3, 2, ((0, 1), (1, 0), (2, 1))))


def test_observe_sees_up_to_the_first_object_per_column() -> None:
    w = _world()
    view = w.observe()
    assert view.free == frozenset({(0, 0)})
    assert set(view.objects) == {(1, 0), (0, 1)}
    m = w.metrics()
    assert m["unknown_cells"] == 6 - 3 and not m["explored"]


def test_move_reveals_and_advances_the_clock() -> None:
    w = _world()
    w.observe()
    w.robot.move((0, 1), (0, 0), 2.5)
    assert w.clock.now == 2.5
    view = w.observe()
    assert view.moved == (((0, 1), (0, 0)),)
    assert (1, 1) in view.free and (2, 1) in view.objects
    assert w.observe().moved == ()  # reported once
    assert w.metrics()["actions"] == 1


@pytest.mark.parametrize("src,dst", [((2, 1), (0, 0)),   # occluded source
                                     ((0, 1), (1, 0)),   # occupied destination
                                     ((0, 0), (0, 0)),   # no object
                                     ((0, 1), (5, 0))])  # outside
def test_invalid_moves_fail(src: tuple[int, int], dst: tuple[int, int]) -> None:
    w = _world()
    with pytest.raises(PrimitiveFailure):
        w.robot.move(src, dst, 1.0)
    assert w.actions == 0


def test_generator_is_seeded_and_counts_objects() -> None:
    a = generate_grid(4, 4, 8, seed=3)
    assert a == generate_grid(4, 4, 8, seed=3)
    assert len(a.objects) == 8 and a.target is None
    assert a != generate_grid(4, 4, 8, seed=4)
    t = generate_grid(4, 4, 8, seed=3, target=True)
    assert t.objects == a.objects and t.target in t.objects
    with pytest.raises(ValueError):
        generate_grid(2, 2, 5, seed=0)


def test_make_grid_from_file_and_spec(tmp_path) -> None:
    f = tmp_path / "g.yaml"
    f.write_text('layout:\n  - "T ."\n  - "o ."\n')
    w = make_grid(str(f), seed=0)
    assert (w.rows, w.cols) == (2, 2) and w.target_cell() == (1, 0)
    assert not w.metrics()["target_found"]
    w.robot.move((0, 0), (0, 1), 1.0)
    w.observe()
    assert w.metrics()["target_found"]
    spec = GridSpec(2, 2, ((0, 0),))
    assert make_grid(spec, seed=0).spec is spec
    assert make_grid(None, 7, rows=3, cols=4, objects=6).spec == generate_grid(3, 4, 6, 7)


def test_log_to_null_recorder_and_image_shape() -> None:
    w = _world()
    w.log_to(NullRecorder())
    img = w.image()
    assert img.shape[2] == 3 and img.shape[0] == 3 * img.shape[1] // 2
