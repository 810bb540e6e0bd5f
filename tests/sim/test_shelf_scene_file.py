"""Shelf scene files: the examples load, every error names FILE:LINE:COL and what is wrong."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from bt_clutter.sim.shelf_scene_file import load_shelf_scene, shelf_scene_to_yaml
from bt_clutter.sim.shelf_scenes import generate_shelf_scene, validate_objects
from bt_clutter.yamlsrc import SourceFileError

ROOT = Path(__file__).resolve().parents[2]


def problems(tmp_path: Path, text: str) -> list[tuple[int, int, str]]:
    path = tmp_path / "shelf.yaml"
    path.write_text(text)
    with pytest.raises(SourceFileError) as err:
        load_shelf_scene(path)
    assert all(p.file == str(path) for p in err.value.problems)
    return [(p.line, p.col, p.message) for p in err.value.problems]


@pytest.mark.parametrize("name", ["thesis-video", "fig-3-10", "generated", "decoy"])
def test_example_shelf_scenes_load(name):
    scene = load_shelf_scene(ROOT / "trees" / "shelves" / f"{name}.yaml")
    assert validate_objects(scene.objects) == []
    assert sum(o.target for o in scene.objects) == 1


def test_round_trip_through_yaml(tmp_path):
    scene = generate_shelf_scene(n_objects=5, target_depth=1, seed=2)
    path = tmp_path / "s.yaml"
    path.write_text(shelf_scene_to_yaml(scene))
    loaded = load_shelf_scene(path)
    for a, b in zip(scene.objects, loaded.objects, strict=True):
        assert (a.kind, a.color, a.target) == (b.kind, b.color, b.target)
        assert abs(a.x - b.x) < 1e-4 and abs(a.y - b.y) < 1e-4 and abs(a.yaw - b.yaw) < 1e-3


def test_every_problem_of_a_bad_file_is_positioned(tmp_path):
    found = problems(tmp_path, """\
name: bad
objects:
  - {kind: cerial_box, color: blue, x: 0.54, y: -0.10}
  - {kind: can, color: green, x: 0.54, y: 0.10, yw: 10}
  - {shape: box, size: [0.05, 0.06], color: yellow, x: 0.6, y: 0.0}
  - {kind: can, colour: green, x: 0.6, y: 0.2}
  - {kind: bottle, color: pink, x: 0.6, y: 0.2, target: yes please}
""")
    messages = {(line, col): msg for line, col, msg in found}
    assert "unknown kind 'cerial_box' (did you mean 'cereal_box'?)" in messages[(3, 12)]
    assert "unknown key 'yw' in an object (did you mean 'yaw'?)" in messages[(4, 49)]
    assert "size of a box must be a list [x, y, height]" in messages[(5, 24)]
    assert "unknown key 'colour'" in messages[(6, 17)] and "'color'" in messages[(6, 17)]
    assert any("unknown colour 'pink'" in m for m in messages.values())
    assert any("target must be true or false" in m for m in messages.values())


def test_geometry_errors_name_the_objects_line(tmp_path):
    found = problems(tmp_path, """\
objects:
  - {kind: can, color: green, x: 0.55, y: 0.0}
  - {shape: box, size: [0.05, 0.05, 0.115], color: red, x: 0.555, y: 0.02}
  - {kind: bottle, color: blue, x: 0.95, y: 0.0}
""")
    text = "\n".join(f"{line}:{col}: {msg}" for line, col, msg in found)
    assert "3:5: the object at line 3 overlaps the object at line 2" in text
    assert "3:5: the object at line 3 is red like the target and 0.115 m tall" in text
    assert "4:5: the object at line 4" in text and "does not stand inside the shelf" in text
    assert "exactly one object with target: true" in text


def test_either_objects_or_generate(tmp_path):
    both = problems(tmp_path, "objects: []\ngenerate: {objects: 3}\n")
    assert any("either objects or generate" in m for _, _, m in both)
    impossible = problems(tmp_path, "generate: {objects: 1, target_depth: 2, sed: 3}\n")
    assert any("unknown key 'sed' in generate (did you mean 'seed'?)" in m for _, _, m in impossible)


@pytest.mark.slow
def test_cli_reports_a_bad_scene_file_cleanly(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects:\n  - {kind: caan, color: green, x: 0.55, y: 0.0}\n")
    result = subprocess.run([sys.executable, "-m", "bt_clutter", "run", "trees/shelf_search.yaml",
                             "--scene", str(bad)], capture_output=True, text=True, cwd=ROOT,
                            timeout=120)
    assert result.returncode == 2
    assert f"{bad}:2:12: unknown kind 'caan' (did you mean 'can'?)" in result.stderr
    assert "Traceback" not in result.stderr


def test_decoys_of_the_target_colour_need_another_height(tmp_path):
    """Perception tells the target by colour, footprint and its top's height; only the
    height survives partial occlusion, so a red decoy must differ by 3 cm in height."""
    decoy = load_shelf_scene(ROOT / "trees" / "shelves" / "decoy.yaml")
    red = [o for o in decoy.objects if o.color == "red" and not o.target]
    assert len(red) == 2 and {o.height > 0.1 for o in red} == {True, False}
    path = tmp_path / "ok.yaml"
    path.write_text("""\
objects:
  - {kind: can, color: red, x: 0.55, y: 0.0}
  - {shape: box, size: [0.05, 0.05, 0.07], color: red, x: 0.55, y: 0.2}
  - {kind: salt_shaker, target: true, x: 0.66, y: 0.0}
""")
    assert len(load_shelf_scene(path).objects) == 3  # 3 cm taller, 3 cm lower: decoys
    found = problems(tmp_path, """\
objects:
  - {shape: box, size: [0.06, 0.08, 0.12], color: red, x: 0.55, y: 0.0}
  - {kind: salt_shaker, target: true, x: 0.66, y: 0.0}
""")
    assert [(line, col) for line, col, _ in found] == [(2, 5)]
    assert "at least 3 cm taller or lower" in found[0][2]
