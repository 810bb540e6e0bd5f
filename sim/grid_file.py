"""Grid world files: a grid world described in YAML (format: ``docs/grid-format.md``).

A grid is drawn as it is seen from above with the camera at the bottom (as in
thesis Fig. 3.3): the first ``layout`` line is the back row, the last one the
front row. ``.`` is a free cell, ``o`` an object, ``T`` the target object::

    name: thesis-3x4
    layout:
      - ". o . o"
      - "o . o ."
      - "o . . o"

or, equivalently, with sizes and cells (``[row, col]``, row 0 = front)::

    rows: 3
    cols: 4
    objects: [[0, 0], [0, 3], [1, 0], [1, 2], [2, 1], [2, 3]]
    target: [1, 2]

Every problem of a file is reported at once as ``FILE:LINE:COL: message``
(:class:`bt_clutter.yamlsrc.SourceFileError`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from bt_clutter.yamlsrc import (
    Problem,
    SourceFileError,
    YList,
    YMap,
    YNode,
    YScalar,
    did_you_mean,
    load_yaml_file,
    loads,
)

Cell = tuple[int, int]
MAX_SIDE = 16
KEYS = ("name", "doc", "rows", "cols", "layout", "objects", "target")


@dataclass(frozen=True)
class GridSpec:
    """A grid world description: size, object cells and the optional target cell."""

    rows: int
    cols: int
    objects: tuple[Cell, ...]
    target: Cell | None = None
    name: str = "grid"

    def __post_init__(self) -> None:
        if not (1 <= self.rows <= MAX_SIDE and 1 <= self.cols <= MAX_SIDE):
            raise ValueError(f"grid size must be 1..{MAX_SIDE} per side, got "
                             f"{self.rows}x{self.cols}")
        if len(set(self.objects)) != len(self.objects):
            raise ValueError("at most one object per cell")
        for r, c in self.objects:
            if not (0 <= r < self.rows and 0 <= c < self.cols):
                raise ValueError(f"object cell {(r, c)} outside the {self.rows}x{self.cols} grid")
        if self.target is not None and self.target not in self.objects:
            raise ValueError(f"target {self.target} is not an object cell")

    def layout(self) -> list[str]:
        """The grid as ``layout`` lines (back row first)."""
        objs = set(self.objects)
        lines = []
        for r in reversed(range(self.rows)):
            chars = []
            for c in range(self.cols):
                cell = (r, c)
                chars.append("T" if cell == self.target else "o" if cell in objs else ".")
            lines.append(" ".join(chars))
        return lines

    def to_yaml(self) -> str:
        body = "\n".join(f'  - "{line}"' for line in self.layout())
        return f"name: {self.name}\nlayout:\n{body}\n"





def _int(node: YNode | None, what: str, problems: list[Problem], lo: int, hi: int) -> int | None:
    if node is None:
        return None
    v = node.value if isinstance(node, YScalar) else None
    if not isinstance(v, int) or isinstance(v, bool):
        problems.append(node.problem(f"{what}: expected an integer, got {node.kind}"
                                     if not isinstance(node, YScalar) else
                                     f"{what}: expected an integer, got {v!r}"))
        return None
    if not lo <= v <= hi:
        problems.append(node.problem(f"{what}: expected {lo}..{hi}, got {v}"))
        return None
    return v


def _cell(node: YNode, what: str, problems: list[Problem], rows: int | None,
          cols: int | None) -> Cell | None:
    if not (isinstance(node, YList) and len(node) == 2):
        problems.append(node.problem(f"{what}: expected [row, col], got {node.kind}"))
        return None
    r = _int(node.items[0], f"{what} row", problems, 0, (rows or MAX_SIDE) - 1)
    c = _int(node.items[1], f"{what} col", problems, 0, (cols or MAX_SIDE) - 1)
    if r is None or c is None:
        return None
    return (r, c)


def parse_grid(doc: YNode) -> GridSpec:
    """A :class:`GridSpec` from a positioned YAML document; raises SourceFileError."""
    problems: list[Problem] = []
    if not isinstance(doc, YMap):
        raise SourceFileError([doc.problem(f"expected a grid world (a mapping), got {doc.kind}")])
    for key in doc.entries:
        if key not in KEYS:
            problems.append(doc.key_node(key).problem(
                f"unknown key {key!r}{did_you_mean(key, KEYS)}; expected one of {', '.join(KEYS)}"))
    name_node = doc.get("name")
    name = "grid"
    if name_node is not None:
        if isinstance(name_node, YScalar) and isinstance(name_node.value, str):
            name = name_node.value
        else:
            problems.append(name_node.problem("name: expected a string"))
    rows = _int(doc.get("rows"), "rows", problems, 1, MAX_SIDE)
    cols = _int(doc.get("cols"), "cols", problems, 1, MAX_SIDE)
    objects: list[Cell] = []
    target: Cell | None = None
    layout = doc.get("layout")
    listed = doc.get("objects")
    if layout is not None and listed is not None:
        problems.append(doc.key_node("objects").problem(
            "give either 'layout' or 'objects', not both"))
    if layout is None and listed is None:
        problems.append(doc.problem("a grid needs 'layout' (drawn rows) or 'objects' "
                                    "with 'rows' and 'cols'"))
    if layout is not None:
        if not isinstance(layout, YList) or len(layout) == 0:
            problems.append(layout.problem("layout: expected a non-empty list of row strings"))
        else:
            lines: list[tuple[YNode, str]] = []
            for item in layout:
                if isinstance(item, YScalar) and isinstance(item.value, str):
                    lines.append((item, item.value.replace(" ", "")))
                else:
                    problems.append(item.problem("layout row: expected a string such as \". o .\""))
            n_rows = len(layout)
            widths = {len(text) for _, text in lines}
            n_cols = len(lines[0][1]) if lines else 0
            if len(widths) > 1:
                for node, text in lines:
                    if len(text) != n_cols:
                        problems.append(node.problem(
                            f"layout row has {len(text)} cells, the first row has {n_cols}"))
            if rows is not None and rows != n_rows:
                problems.append(doc["rows"].problem(f"rows: {rows} but layout has {n_rows} rows"))
            if cols is not None and lines and cols != n_cols:
                problems.append(doc["cols"].problem(f"cols: {cols} but layout rows have "
                                                    f"{n_cols} cells"))
            if not 1 <= n_rows <= MAX_SIDE or not 1 <= n_cols <= MAX_SIDE:
                problems.append(layout.problem(f"layout: grid size must be 1..{MAX_SIDE} per side"))
            rows, cols = n_rows, n_cols
            for i, (node, text) in enumerate(lines):
                r = n_rows - 1 - i
                for c, ch in enumerate(text):
                    if ch == ".":
                        continue
                    if ch in "oT":
                        objects.append((r, c))
                        if ch == "T":
                            if target is not None:
                                problems.append(node.problem("layout: more than one target 'T'"))
                            target = (r, c)
                    else:
                        problems.append(node.problem(
                            f"layout: unknown cell {ch!r}; use '.' free, 'o' object, 'T' target"))
    if listed is not None:
        if rows is None or cols is None:
            problems.append(listed.problem("objects: 'rows' and 'cols' are required with "
                                           "'objects'"))
        if not isinstance(listed, YList):
            problems.append(listed.problem(f"objects: expected a list of [row, col], "
                                           f"got {listed.kind}"))
        else:
            for item in listed:
                cell = _cell(item, "object", problems, rows, cols)
                if cell is None:
                    continue
                if cell in objects:
                    problems.append(item.problem(f"object cell {list(cell)} is listed twice"))
                    continue
                objects.append(cell)
    target_node = doc.get("target")
    if target_node is not None:
        if layout is not None:
            problems.append(target_node.problem("target: mark the target with 'T' in the layout"))
        else:
            cell = _cell(target_node, "target", problems, rows, cols)
            if cell is not None and cell not in objects:
                problems.append(target_node.problem(f"target {list(cell)} is not an object cell"))
            else:
                target = cell
    if problems:
        raise SourceFileError(problems)
    assert rows is not None and cols is not None
    return GridSpec(rows, cols, tuple(sorted(objects)), target, name)


def load_grid_file(path: str | Path) -> GridSpec:
    """Read a grid world file; every problem is reported as ``FILE:LINE:COL``."""
    return parse_grid(load_yaml_file(path))


def loads_grid(text: str, file: str = "<string>") -> GridSpec:
    return parse_grid(loads(text, file))
