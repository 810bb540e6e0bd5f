"""Scene files: example files load, every error names FILE:LINE:COL and what is wrong."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from bt_clutter.sim import scene_geometry, scenes
from bt_clutter.sim.scene_file import Scene, load_scene_file, resolve_scene, scene_to_yaml
from bt_clutter.yamlsrc import SourceFileError

ROOT = Path(__file__).resolve().parents[2]
H = scenes.BRICK_HEIGHT


def problems(tmp_path: Path, text: str) -> list[tuple[int, int, str]]:
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(SourceFileError) as err:
        load_scene_file(path)
    for p in err.value.problems:
        assert p.file == str(path)
    return [(p.line, p.col, p.message) for p in err.value.problems]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["uncluttered", "cluttered", "piled", "pathological",
                                  "dense-generated"])
def test_example_scene_files_load_cleanly(name: str) -> None:
    scene = load_scene_file(ROOT / "trees" / "scenes" / f"{name}.yaml")
    assert scene.name == name
    assert len(scene.bricks) == 18
    assert scene_geometry.validate_bricks(scene.bricks) == []


def test_example_densities_match_the_thesis() -> None:
    def density(name: str) -> float:
        return load_scene_file(ROOT / "trees" / "scenes" / f"{name}.yaml").density

    assert density("cluttered") == pytest.approx(526.3, rel=0.01)
    assert density("piled") == pytest.approx(857.1, rel=0.01)
    assert density("uncluttered") < 276.5


def test_explicit_bricks_with_yaw_in_degrees_and_piles(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "sort_by: size\n"
        "bricks:\n"
        "  - {id: base, size: 2x4, color: blue, x: 0.5, y: 0.0, yaw: 90}\n"
        "  - {size: 2x2, color: red, x: 0.5, y: 0.01, on: base}\n"
        "  - {size: 2x2, color: green, x: 0.5, y: 0.0, on: 1}\n"
        "  - {size: 2x2, color: yellow, x: 0.6, y: 0.1, z: 0.0096}\n")
    scene = load_scene_file(path)
    assert scene.sort_by == "size" and scene.name == "s"
    base, mid, top, flat = scene.bricks
    assert base.yaw == pytest.approx(math.pi / 2)
    assert base.z == pytest.approx(H / 2)
    assert mid.z == pytest.approx(1.5 * H) and top.z == pytest.approx(2.5 * H)
    assert flat.z == pytest.approx(0.0096)
    assert (mid.line, mid.col) == (4, 5)


def test_generate_form_gives_the_generators_scene(tmp_path: Path) -> None:
    path = tmp_path / "g.yaml"
    path.write_text("generate: {n_bricks: 10, density: 400, piled: 1, seed: 3, yaw: aligned}\n")
    scene = load_scene_file(path)
    assert scene.bricks == [scenes.with_line(b, 1, 11) for b in scenes.generate_scene(
        n_bricks=10, density=400, piled=1, seed=3, yaw="aligned")]
    assert scene.generate == {"pattern": "clutter", "n_bricks": 10, "seed": 3, "density": 400.0,
                              "piled": 1, "yaw": "aligned"}


def test_round_trip_through_scene_to_yaml(tmp_path: Path) -> None:
    bricks = scenes.generate_scene(n_bricks=18, density=857.1, piled=4, seed=11)
    path = tmp_path / "rt.yaml"
    path.write_text(scene_to_yaml(Scene(bricks, sort_by="color", name="rt")))
    back = load_scene_file(path)
    assert back.name == "rt" and back.sort_by == "color"
    for a, b in zip(bricks, back.bricks, strict=True):
        assert (a.size, a.color) == (b.size, b.color)
        assert a.x == pytest.approx(b.x, abs=1e-4) and a.y == pytest.approx(b.y, abs=1e-4)
        assert a.z == pytest.approx(b.z, abs=1e-9)
        assert math.remainder(a.yaw - b.yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-3)


@pytest.mark.slow
def test_resolve_scene_accepts_none_paths_and_lists() -> None:
    assert resolve_scene(None, seed=2).bricks == scenes.default_scene(2)
    assert resolve_scene(ROOT / "trees" / "scenes" / "piled.yaml").name == "piled"
    bricks = scenes.pathological_scene(4)
    assert resolve_scene(bricks).bricks == bricks


# --------------------------------------------------------------------------- errors


def test_unknown_colour_and_size_suggest_the_closest_name(tmp_path: Path) -> None:
    got = problems(tmp_path, "bricks:\n"
                             "  - {size: 2x44, color: rde, x: 0.5, y: 0.0}\n")
    assert got == [
        (2, 12, "unknown brick size '2x44' (did you mean '2x4'?); known: 2x2, 2x4"),
        (2, 25, "unknown colour 'rde' (did you mean 'red'?); known: red, green, blue, yellow"),
    ]


def test_unknown_key_suggests_and_missing_field_is_named(tmp_path: Path) -> None:
    got = problems(tmp_path, "bricks:\n"
                             "  - size: 2x2\n"
                             "    colour: red\n"
                             "    x: 0.5\n"
                             "    y: 0.0\n")
    assert (3, 5, "unknown key 'colour' in a brick (did you mean 'color'?); known: size, color, "
                  "x, y, z, yaw, on, id") in got
    assert (2, 5, "brick 0 is missing 'color' (the brick colour, one of red, green, blue, "
                  "yellow)") in got


def test_mistyped_fields(tmp_path: Path) -> None:
    got = problems(tmp_path, "sort_by: colour\n"
                             "bricks:\n"
                             "  - {size: 2x2, color: red, x: near, y: true, yaw: [1]}\n")
    assert (1, 10, "unknown sort_by 'colour' (did you mean 'color'?); known: color, size") in got
    assert (3, 32, "x (metres) must be a number, got 'near'") in got
    assert (3, 41, "y (metres) must be a number, got True") in got
    assert (3, 52, "yaw (degrees) must be a number, got a list") in got


def test_overlapping_bricks_name_both_lines(tmp_path: Path) -> None:
    got = problems(tmp_path, "bricks:\n"
                             "  - {size: 2x4, color: red, x: 0.50, y: 0.0}\n"
                             "  - {size: 2x2, color: blue, x: 0.60, y: 0.0}\n"
                             "  - {size: 2x2, color: green, x: 0.52, y: 0.01}\n")
    assert len(got) == 1
    line, col, message = got[0]
    assert (line, col) == (4, 5)
    assert message.startswith("the brick at line 2 and the brick at line 4 overlap")


def test_off_table_floating_and_sunk_bricks(tmp_path: Path) -> None:
    got = problems(tmp_path, "bricks:\n"
                             "  - {size: 2x2, color: red, x: 0.84, y: 0.0}\n"
                             "  - {size: 2x2, color: blue, x: 0.5, y: 0.0, z: 0.05}\n"
                             "  - {size: 2x2, color: green, x: 0.5, y: 0.1, z: 0.002}\n"
                             "  - {size: 2x2, color: green, x: 0.5, y: -0.1}\n"
                             "  - {size: 2x2, color: red, x: 0.5, y: -0.1, z: 0.02}\n")
    by_line = {line: (col, msg) for line, col, msg in got}
    assert by_line[2][0] == 5 and "off the table" in by_line[2][1]
    assert "floats" in by_line[3][1]
    assert "into the table" in by_line[4][1]
    # z = 0.02 is 0.4 mm into the brick below: intersecting, not resting
    assert by_line[6][1].startswith("the brick at line 5 and the brick at line 6 overlap")
    assert set(by_line) == {2, 3, 4, 6}


def test_bad_on_references(tmp_path: Path) -> None:
    got = problems(tmp_path, "bricks:\n"
                             "  - {id: a, size: 2x2, color: red, x: 0.5, y: 0.0, on: 7}\n"
                             "  - {size: 2x2, color: red, x: 0.6, y: 0.0, on: b}\n"
                             "  - {size: 2x2, color: red, x: 0.4, y: 0.0, on: 2}\n"
                             "  - {size: 2x2, color: red, x: 0.4, y: 0.1, z: 0.03, on: 0}\n")
    msgs = {(line, col): m for line, col, m in got}
    assert msgs[(2, 56)].startswith("on: 7 is not a brick index")
    assert msgs[(3, 49)] == "on: no brick has id 'b'; known: a"
    assert msgs[(4, 49)] == "a brick cannot rest on itself"
    assert msgs[(5, 54)] == "give either z or on, not both"


def test_file_level_errors(tmp_path: Path) -> None:
    assert problems(tmp_path, "name: x\n") == [
        (1, 1, "a scene file needs bricks: (a list) or generate: (generator parameters)")]
    got = problems(tmp_path, "bricks: []\ngenerate: {}\nsortby: color\n")
    assert (2, 1, "give either bricks or generate, not both") in got
    assert (3, 1, "unknown key 'sortby' in a scene file (did you mean 'sort_by'?); known: name, "
                  "sort_by, bricks, generate") in got
    assert problems(tmp_path, "- 1\n") == [
        (1, 1, "a scene file must be a mapping with bricks: or generate:, got list")]


def test_generate_errors(tmp_path: Path) -> None:
    got = problems(tmp_path, "generate:\n"
                             "  n_bricks: 18.5\n"
                             "  density: 5\n"
                             "  colors: [red, bleu]\n"
                             "  seeds: 3\n")
    assert (2, 13, "n_bricks must be a whole number, got 18.5") in got
    assert (4, 17, "unknown colour 'bleu' (did you mean 'blue'?); known: red, green, blue, "
                   "yellow") in got
    assert any(line == 5 and "did you mean 'seed'?" in m for line, _, m in got)
    got = problems(tmp_path, "generate: {n_bricks: 18, density: 5}\n")
    assert got[0][:2] == (1, 11) and got[0][2].startswith("cannot generate this scene:")
    got = problems(tmp_path, "generate: {pattern: pathological, density: 500}\n")
    assert got == [(1, 35, "density does not apply to pattern pathological")]


def test_yaml_syntax_errors_have_positions(tmp_path: Path) -> None:
    got = problems(tmp_path, "bricks:\n  - {size: 2x2\n")
    assert len(got) == 1 and got[0][2].startswith("YAML syntax error")


def test_bricks_edge_to_edge_touch_and_do_not_overlap(tmp_path: Path) -> None:
    # Two 2x2 centres 31.8 mm apart, and one 0.4 mm into its neighbour: contact.
    path = tmp_path / "touching.yaml"
    path.write_text("bricks:\n"
                    "  - {size: 2x2, color: red, x: 0.50, y: 0.0}\n"
                    "  - {size: 2x2, color: blue, x: 0.5318, y: 0.0}\n"
                    "  - {size: 2x2, color: green, x: 0.50, y: 0.0314}\n")
    assert len(load_scene_file(path).bricks) == 3
    # 0.6 mm into each other is an overlap, and the message says how much.
    got = problems(tmp_path, "bricks:\n"
                             "  - {size: 2x2, color: red, x: 0.50, y: 0.0}\n"
                             "  - {size: 2x2, color: blue, x: 0.5312, y: 0.0}\n")
    assert len(got) == 1 and "0.6 mm into each other" in got[0][2]


def test_touching_bricks_start_a_hair_apart() -> None:
    from bt_clutter.domain.duplo import BrickSpec
    from bt_clutter.sim.scene_geometry import SPAWN_GAP, footprint_gap, separate_touching

    a = BrickSpec("2x2", "red", 0.50, 0.0, 0.0096)
    b = BrickSpec("2x2", "blue", 0.5314, 0.0, 0.0096)  # 0.4 mm in
    c = BrickSpec("2x2", "green", 0.50, 0.0, 0.0288)  # on a: not moved
    out = separate_touching([a, b, c])
    assert footprint_gap(out[0], out[1]) >= SPAWN_GAP - 1e-9
    assert out[0] == a and out[2] == c and out[1].y == b.y


def brick_lines(rows: list[tuple[float, float]]) -> str:
    return "bricks:\n" + "".join(f"  - {{size: 2x4, color: red, x: {x}, y: {y}}}\n"
                                 for x, y in rows)


def test_the_work_a_file_asks_for_is_bounded(tmp_path: Path) -> None:
    """Issue 25: at most MAX_SCENE_BRICKS bricks listed, refused before any pairwise
    check, and generated scenes within the bounds that keep packing to seconds; a copied brick is one problem with a count; a heap gives at most
    one message per brick, not one per pair."""
    limit = scene_geometry.MAX_SCENE_BRICKS
    [(line, _, msg)] = problems(tmp_path, brick_lines([(0.5, 0.0)] * (limit + 1)))
    assert line == 2 and f"at most {limit} bricks" in msg and f"lists {limit + 1}" in msg
    most = scene_geometry.MAX_GENERATED_BRICKS
    [(_, _, msg)] = problems(tmp_path, f"generate: {{n_bricks: {limit * 1000}}}\n")
    assert f"n_bricks must be 1..{most}" in msg
    [(_, _, msg)] = problems(tmp_path, "generate: {n_bricks: 30, density: 1000}\n")
    assert "density must be in 0..900 bricks/m²" in msg and "got 1000" in msg
    [(line, _, msg)] = problems(tmp_path, brick_lines([(0.5, 0.0)] * limit))
    assert line == 3 and f"the brick at line 2 is listed {limit} times" in msg
    copied_off = [m for _, _, m in problems(tmp_path, brick_lines([(0.95, 0.0)] * 5))]
    assert len(copied_off) == 2  # the copies once, and off the table once (the first copy)
    assert sum("listed 5 times" in m for m in copied_off) == 1
    assert sum("off the table" in m for m in copied_off) == 1
    heap = problems(tmp_path, brick_lines([(0.5 + 0.001 * i, 0.0) for i in range(40)]))
    assert len(heap) == 39 and "also overlaps 38 other earlier bricks" in heap[-1][2]


def test_a_generated_scene_is_checked_like_a_written_one(tmp_path: Path, monkeypatch) -> None:
    """A generator whose bricks do not fit the table is an error at its generate:, never
    a scene whose bricks are lost before the run (the pathological rows of 300 bricks
    were wider than the table)."""
    assert any("off the table" in p.message for p in
               scene_geometry.validate_bricks(scenes.pathological_scene(300)))
    monkeypatch.setattr(scenes, "pathological_scene",
                        lambda **kw: [scenes.BrickSpec("2x4", "red", 0.95, 0.0, H / 2)])
    [(line, col, msg)] = problems(tmp_path, "generate: {pattern: pathological, n_bricks: 1}\n")
    assert (line, col) == (1, 11) and "the generated scene is not valid" in msg
    assert "off the table" in msg


def test_a_brick_on_the_table_beyond_the_arms_reach_is_refused_at_its_line(tmp_path: Path) -> None:
    # the world would count it lost from the start (test_tabletop): the file says so first
    got = problems(tmp_path, "bricks:\n"
                             "  - {size: 2x2, color: red, x: 0.50, y: 0.0}\n"
                             "  - {size: 2x2, color: blue, x: 0.80, y: 0.36}\n")
    assert [(line, col) for line, col, _ in got] == [(3, 5)]
    assert "out of the arm's reach (at most 0.72 m" in got[0][2]
