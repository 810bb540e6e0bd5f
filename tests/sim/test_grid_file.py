"""Grid world files: both syntaxes, and every problem with its position."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_clutter.sim.grid_file import GridSpec, load_grid_file, loads_grid
from bt_clutter.yamlsrc import SourceFileError

ROOT = Path(__file__).resolve().parents[2]


def test_layout_and_cells_describe_the_same_grid() -> None:
    a = loads_grid('layout:\n  - ". o . o"\n  - "o . T ."\n  - "o . . o"\n')
    b = loads_grid("rows: 3\ncols: 4\nobjects: [[0, 0], [0, 3], [1, 0], [1, 2], [2, 1], [2, 3]]\n"
                   "target: [1, 2]\n")
    assert (a.rows, a.cols, a.objects, a.target) == (b.rows, b.cols, b.objects, b.target)
    assert a.layout() == [". o . o", "o . T .", "o . . o"]
    assert loads_grid(a.to_yaml()).objects == a.objects


def _problems(text: str) -> list[str]:
    with pytest.raises(SourceFileError) as err:
        loads_grid(text, "g.yaml")
    return [str(p) for p in err.value.problems]


def test_errors_carry_positions_and_are_all_reported() -> None:
    probs = _problems('layuot: 1\nlayout:\n  - ". o"\n  - "o x ."\n')
    text = "\n".join(probs)
    assert "g.yaml:1:1: unknown key 'layuot' (did you mean 'layout'?)" in text
    assert any(p.startswith("g.yaml:4:5:") and "3 cells" in p for p in probs)
    assert any(p.startswith("g.yaml:4:5:") and "'x'" in p for p in probs)


def test_cell_list_errors() -> None:
    probs = _problems("rows: 2\ncols: 2\nobjects: [[0, 0], [0, 0], [2, 1], [a, 1]]\n"
                      "target: [1, 1]\n")
    text = "\n".join(probs)
    assert "g.yaml:3:19: object cell [0, 0] is listed twice" in text
    assert "g.yaml:3:28: object row: expected 0..1, got 2" in text
    assert "g.yaml:3:36: object row: expected an integer" in text
    assert "g.yaml:4:9: target [1, 1] is not an object cell" in text


def test_missing_grid_and_both_forms() -> None:
    assert any("needs 'layout'" in p for p in _problems("name: x\n"))
    assert any("not both" in p for p in _problems('rows: 1\ncols: 1\nobjects: []\nlayout: ["."]\n'))


def test_shipped_grid_files_load() -> None:
    files = sorted((ROOT / "trees" / "grids").glob("*.yaml"))
    assert files
    for f in files:
        assert isinstance(load_grid_file(f), GridSpec)
