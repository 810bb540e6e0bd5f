"""`bt-clutter validate` on every kind of file the project reads: trees, tabletop
scenes, grids, shelf scenes and context files, each by its own rules with positions."""

from __future__ import annotations

import pytest

from bt_clutter.programs.cli import main
from bt_clutter.shipped import trees_dir

SHIPPED = sorted(str(p.relative_to(trees_dir())) for p in trees_dir().rglob("*.yaml"))


def validate(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["validate", *args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_file_validates(capsys, name):
    code, out, err = validate(capsys, str(trees_dir() / name))
    assert code == 0, err
    assert out.strip().endswith(")") and ": ok (" in out


@pytest.mark.parametrize("name, says", [
    ("shelves/fig-3-10.yaml", "ok (shelf scene file 'fig-3-10', 5 objects and the target)"),
    ("shelves/generated.yaml", "ok (shelf scene file 'six-deep', 6 objects and the target)"),
    ("shelves/decoy.yaml", "ok (shelf scene file 'decoy', 6 objects and the target)"),
    ("contexts/default.yaml", "ok (context file 'default', 5 categories, 2 groups)"),
    ("grids/thesis_3x4_6.yaml", "ok (grid file 'thesis-3x4-6', 3x4, 6 objects)"),
    ("scenes/piled.yaml", "ok (tabletop scene file 'piled', 18 bricks)"),
    ("subtrees/horizon.yaml", "ok (3 nodes, tree 'horizon')"),
])
def test_each_kind_is_told_and_described(capsys, name, says):
    code, out, _ = validate(capsys, str(trees_dir() / name))
    assert code == 0 and out.strip().endswith(says), out


def test_shipped_names_of_every_kind(capsys):
    code, out, _ = validate(capsys, "--kind", "shelf", "fig-3-10")
    assert code == 0 and "shelf scene file 'fig-3-10'" in out
    code, out, _ = validate(capsys, "thesis-levels", "horizon", "sort")
    assert code == 0 and out.count(": ok (") == 3 and "context file 'thesis-levels'" in out


# One bad file of each kind: (file name, text, the problems' exact lines).
BAD = [
    pytest.param("shelf.yaml", """\
name: bad
objects:
  - {kind: cann, color: yellow, x: 0.55, y: -0.06}
  - {kind: salt_shaker, target: true, x: 0.65}
""", [":3:12: unknown kind 'cann' (did you mean 'can'?); known: salt_shaker, juice_box, "
      "tea_box, can, bottle, cereal_box, pot",
      ":4:5: object 1 is missing 'y' (y of the footprint's centre in metres (world frame))"],
        id="shelf scene"),
    pytest.param("shelf_gen.yaml", "generate: {objects: 3, target_dept: 1}\n",
                 [":1:24: unknown key 'target_dept' in generate (did you mean 'target_depth'?); "
                  "known: objects, target_depth, hidden, large, seed, columns, rows"],
                 id="generated shelf scene"),
    pytest.param("ctx.yaml", """\
context: c
categories:
  - name: A
  - {name: B, objetcs: [x]}
groups: [[A, C]]
levels: {high: -1}
""", [":4:15: unknown category key 'objetcs' (did you mean 'objects'?); expected one of "
      "name, objects",
      ":5:14: unknown category 'C'; categories are A, B",
      ":6:16: levels.high: expected a positive number, got -1"], id="context"),
    pytest.param("grid.yaml", 'layout:\n  - ". o x"\n  - "o ."\n',
                 [":2:5: layout: unknown cell 'x'; use '.' free, 'o' object, 'T' target",
                  ":3:5: layout row has 2 cells, the first row has 3"], id="grid"),
    pytest.param("scene.yaml", "bricks:\n  - {size: 2x3, color: red, x: 0.5, y: 0.0}\n",
                 [":2:12: unknown brick size '2x3' (did you mean '2x4'?); known: 2x2, 2x4"],
                 id="tabletop scene"),
    pytest.param("tree.yaml", "tree: t\nroot:\n  sequence: [succes]\n",
                 [":3:14: unknown node type 'succes' (did you mean 'success'?)"], id="tree"),
]


@pytest.mark.parametrize("name, text, expected", BAD)
def test_a_bad_file_of_each_kind_by_its_own_rules(capsys, tmp_path, name, text, expected):
    path = tmp_path / name
    path.write_text(text)
    code, out, err = validate(capsys, str(path))
    lines = err.strip().splitlines()
    assert code == 2 and out == ""
    assert lines[:-1] == [f"{path}{line}" for line in expected]
    assert lines[-1] == f"{len(expected)} problem{'s' if len(expected) > 1 else ''} found"


def test_the_folder_tells_a_file_its_keys_do_not(capsys, tmp_path):
    (tmp_path / "shelves").mkdir()
    path = tmp_path / "shelves" / "only-name.yaml"
    path.write_text("name: x\n")
    code, _, err = validate(capsys, str(path))
    assert code == 2 and err.startswith(
        f"{path}:1:1: a shelf scene file needs objects: (a list) or generate: ")


def test_kind_forces_the_rules(capsys, tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text("bricks:\n  - {size: 2x2, color: red, x: 0.5, y: 0.0}\n")
    assert validate(capsys, str(path))[0] == 0
    code, _, err = validate(capsys, "--kind", "shelf", str(path))
    assert code == 2 and f"{path}:1:1: unknown key 'bricks' in a shelf scene file" in err


@pytest.mark.parametrize("name, text, kind", [
    ("s.yaml", "objects:\n  - {kind: can, color: red, x: 0.5, y: 0.0}\n", "shelf scene file"),
    ("c.yaml", "categories: [A, B]\n", "context file"),
])
def test_run_names_the_kind_of_a_file_that_is_not_a_tree(capsys, tmp_path, name, text, kind):
    path = tmp_path / name
    path.write_text(text)
    code = main(["run", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(f"{path}:1:1: this is a {kind}, not a tree file"), err
