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
(:class:`bt_clutter.yamlsrc.SourceFileError`; fields checked by
:class:`bt_clutter.file_fields.Fields`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from bt_clutter.file_fields import EXPECTED, Fields, top_mapping
from bt_clutter.yamlsrc import YList, YMap, YNode, YScalar, load_yaml_file, loads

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



def _cell(node: YNode, what: str, f: Fields, rows: int | None, cols: int | None) -> Cell | None:
    if not (isinstance(node, YList) and len(node) == 2):
        f.add(node, f"{what}: expected [row, col], got {node.kind}")
        return None
    r = f.integer(node.items[0], f"{what} row", lo=0, hi=(rows or MAX_SIDE) - 1)
    c = f.integer(node.items[1], f"{what} col", lo=0, hi=(cols or MAX_SIDE) - 1)
    if r is None or c is None:
        return None
    return (r, c)


def _layout(layout: YNode, f: Fields, objects: list[Cell], doc: YMap, rows: int | None,
            cols: int | None) -> tuple[int, int, Cell | None] | None:
    """``rows, cols, target`` of a drawn layout (checked against the ``rows`` and ``cols``
    the file gives); its object cells go to ``objects``."""
    if not isinstance(layout, YList) or len(layout) == 0:
        f.add(layout, "layout: expected a non-empty list of row strings")
        return None
    lines: list[tuple[YNode, str]] = []
    for item in layout:
        if isinstance(item, YScalar) and isinstance(item.value, str):
            lines.append((item, item.value.replace(" ", "")))
        else:
            f.add(item, "layout row: expected a string such as \". o .\"")
    n_rows = len(layout)
    widths = {len(text) for _, text in lines}
    n_cols = len(lines[0][1]) if lines else 0
    if len(widths) > 1:
        for node, text in lines:
            if len(text) != n_cols:
                f.add(node, f"layout row has {len(text)} cells, the first row has {n_cols}")
    if rows is not None and rows != n_rows:
        f.add(doc["rows"], f"rows: {rows} but layout has {n_rows} rows")
    if cols is not None and lines and cols != n_cols:
        f.add(doc["cols"], f"cols: {cols} but layout rows have {n_cols} cells")
    if not 1 <= n_rows <= MAX_SIDE or not 1 <= n_cols <= MAX_SIDE:
        f.add(layout, f"layout: grid size must be 1..{MAX_SIDE} per side")
    target: Cell | None = None
    for i, (node, text) in enumerate(lines):
        r = n_rows - 1 - i
        for c, ch in enumerate(text):
            if ch == ".":
                continue
            if ch in "oT":
                objects.append((r, c))
                if ch == "T":
                    if target is not None:
                        f.add(node, "layout: more than one target 'T'")
                    target = (r, c)
            else:
                f.add(node, f"layout: unknown cell {ch!r}; use '.' free, 'o' object, 'T' target")
    return n_rows, n_cols, target


def parse_grid(doc: YNode) -> GridSpec:
    """A :class:`GridSpec` from a positioned YAML document; raises SourceFileError."""
    doc = top_mapping(doc, "expected a grid world (a mapping),")
    f = Fields(EXPECTED)
    f.keys(doc, KEYS, None)
    name = f.text(doc.get("name"), "name") or "grid"
    rows = f.integer(doc.get("rows"), "rows", lo=1, hi=MAX_SIDE)
    cols = f.integer(doc.get("cols"), "cols", lo=1, hi=MAX_SIDE)
    objects: list[Cell] = []
    target: Cell | None = None
    layout = doc.get("layout")
    listed = doc.get("objects")
    if layout is not None and listed is not None:
        f.add(doc.key_node("objects"), "give either 'layout' or 'objects', not both")
    if layout is None and listed is None:
        f.add(doc, "a grid needs 'layout' (drawn rows) or 'objects' with 'rows' and 'cols'")
    drawn = _layout(layout, f, objects, doc, rows, cols) if layout is not None else None
    if drawn is not None:
        rows, cols, target = drawn
    if listed is not None:
        if rows is None or cols is None:
            f.add(listed, "objects: 'rows' and 'cols' are required with 'objects'")
        if not isinstance(listed, YList):
            f.add(listed, f"objects: expected a list of [row, col], got {listed.kind}")
        else:
            for item in listed:
                cell = _cell(item, "object", f, rows, cols)
                if cell is None or not f.once(item, cell, objects, f"object cell {list(cell)}"):
                    continue
                objects.append(cell)
    target_node = doc.get("target")
    if target_node is not None:
        if layout is not None:
            f.add(target_node, "target: mark the target with 'T' in the layout")
        else:
            cell = _cell(target_node, "target", f, rows, cols)
            if cell is not None and cell not in objects:
                f.add(target_node, f"target {list(cell)} is not an object cell")
            else:
                target = cell
    f.check()
    assert rows is not None and cols is not None
    return GridSpec(rows, cols, tuple(sorted(objects)), target, name)


def load_grid_file(path: str | Path) -> GridSpec:
    """Read a grid world file; every problem is reported as ``FILE:LINE:COL``."""
    return parse_grid(load_yaml_file(path))


def loads_grid(text: str, file: str = "<string>") -> GridSpec:
    return parse_grid(loads(text, file))
