"""Scene files: the bricks a tabletop run starts with, as YAML a person can write.

A scene file either lists its bricks or asks a generator for them (the full
format, with every field and the errors users see, is ``docs/scene-format.md``):

.. code-block:: yaml

    name: small-pile
    sort_by: color            # optional: color | size
    bricks:
      - {size: 2x4, color: blue, x: 0.50, y: 0.00, yaw: 90}   # yaw in degrees
      - {size: 2x2, color: red, x: 0.50, y: 0.01, on: 0}       # resting on brick 0

.. code-block:: yaml

    generate: {n_bricks: 18, density: 857.1, piled: 4, seed: 4}

The file is read through :func:`bt_clutter.yamlsrc.load_yaml_file` and its fields
checked by :class:`bt_clutter.file_fields.Fields`, so every problem carries
``FILE:LINE:COL``; all problems of a file (unknown names with a
"did you mean", wrong types, unknown keys, overlapping, floating or off-table
bricks) are collected and raised as one :class:`SourceFileError`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bt_clutter.domain.duplo import BRICK_SIZES, COLORS, BrickSpec
from bt_clutter.file_fields import Fields, read_scene_file, suggest
from bt_clutter.sim import scene_geometry, scenes
from bt_clutter.yamlsrc import YMap, YNode

SORT_KEYS = ("color", "size")
TOP_KEYS = {
    "name": "the scene's name (default: the file name without .yaml)",
    "sort_by": "what the bins sort by: color or size (default: the tree's own)",
    "bricks": "the list of bricks",
    "generate": "generator parameters instead of a brick list",
}
BRICK_KEYS = {
    "size": "the brick size, one of " + ", ".join(BRICK_SIZES),
    "color": "the brick colour, one of " + ", ".join(COLORS),
    "x": "x of the brick centre in metres (world frame)",
    "y": "y of the brick centre in metres (world frame)",
    "z": "height of the brick centre above the table top in metres",
    "yaw": "rotation about the vertical axis in degrees",
    "on": "the brick this one rests on (its index, counting from 0, or its id)",
    "id": "a name other bricks can refer to with on:",
}
REQUIRED_BRICK_KEYS = ("size", "color", "x", "y")
GENERATE_KEYS = {
    "pattern": "clutter (default) or pathological",
    "n_bricks": "number of bricks",
    "density": "occupancy density in bricks/m² (clutter only)",
    "piled": "at least this many bricks rest on others (clutter only)",
    "seed": "random seed",
    "yaw": "random or aligned (clutter only)",
    "colors": "list of colours to use",
    "sizes": "list of sizes to use (clutter only)",
}
PATTERNS = ("clutter", "pathological")


@dataclass
class Scene:
    """What a scene file describes: the bricks, and optionally what to sort by."""

    bricks: list[BrickSpec]
    sort_by: str | None = None
    name: str = ""
    source: str | None = None  # the file it came from
    generate: dict[str, Any] | None = field(default=None)  # generator arguments, if generated

    @property
    def density(self) -> float:
        """Occupancy density (bricks/m²) of the bricks' bounding box."""
        return scene_geometry.occupancy_density(self.bricks)


# --------------------------------------------------------------------------- bricks


@dataclass
class _Raw:
    node: YMap
    size: str | None
    color: str | None
    x: float | None
    y: float | None
    z: float | None
    yaw: float
    on: YNode | None
    id: str | None


def _read_brick(node: YNode, index: int, f: Fields) -> _Raw | None:
    if not isinstance(node, YMap):
        f.add(node, f"brick {index} must be a mapping like "
                    "{size: 2x2, color: red, x: 0.5, y: 0.0}, got " + node.kind)
        return None
    f.keys(node, BRICK_KEYS, "a brick")
    for key in REQUIRED_BRICK_KEYS:
        if key not in node:
            f.add(node, f"brick {index} is missing {key!r} ({BRICK_KEYS[key]})")
    size = f.choice(node.get("size"), list(BRICK_SIZES), "brick size")
    color = f.choice(node.get("color"), list(COLORS), "colour")
    x = f.number(node.get("x"), "x (metres)")
    y = f.number(node.get("y"), "y (metres)")
    z = f.number(node.get("z"), "z (metres)")
    yaw = f.number(node.get("yaw"), "yaw (degrees)")
    if "z" in node and "on" in node:
        f.add(node.key_node("on"), "give either z or on, not both")
    ident = f.text(node.get("id"), "id (a name)")
    return _Raw(node, size, color, x, y, z, math.radians(yaw or 0.0), node.get("on"), ident)


def _resolve_z(raws: list[_Raw | None], f: Fields) -> list[float | None]:
    """Centre heights: given z, on top of another brick (``on:``), or on the table."""
    ids: dict[str, int] = {}
    for i, r in enumerate(raws):
        if r is not None and r.id is not None:
            if r.id in ids:
                f.add(r.node["id"], f"id {r.id!r} is already used by brick {ids[r.id]}")
            else:
                ids[r.id] = i
    below: dict[int, int] = {}
    for i, r in enumerate(raws):
        if r is None or r.on is None:
            continue
        value = r.on.plain()
        if isinstance(value, bool) or not isinstance(value, int | str):
            f.add(r.on, f"on must be a brick index or id, got {value!r}")
        elif isinstance(value, int):
            if not 0 <= value < len(raws):
                f.add(r.on, f"on: {value} is not a brick index (bricks are numbered "
                            f"0..{len(raws) - 1} in file order)")
            elif value == i:
                f.add(r.on, "a brick cannot rest on itself")
            else:
                below[i] = value
        elif value not in ids:
            f.add(r.on, f"on: no brick has id {value!r}" + suggest(value, list(ids))
                  if ids else f"on: no brick has id {value!r}")
        elif ids[value] == i:
            f.add(r.on, "a brick cannot rest on itself")
        else:
            below[i] = ids[value]
    z: list[float | None] = [None] * len(raws)
    state: dict[int, str] = {}

    def height(i: int) -> float | None:
        r = raws[i]
        if r is None or r.size is None:
            return None
        if z[i] is not None:
            return z[i]
        half = BRICK_SIZES[r.size][2] / 2.0
        if r.z is not None:
            z[i] = r.z
        elif i in below:
            if state.get(i) == "visiting":
                assert r.on is not None
                f.add(r.on, "bricks rest on each other in a cycle")
                return None
            state[i] = "visiting"
            j = below[i]
            zj = height(j)
            rj = raws[j]
            state[i] = "done"
            if zj is None or rj is None or rj.size is None:
                return None
            z[i] = zj + BRICK_SIZES[rj.size][2] / 2.0 + half
        elif "z" not in r.node and "on" not in r.node:
            z[i] = half
        return z[i]

    for i in range(len(raws)):
        height(i)
    return z


def _bricks(node: YNode, f: Fields) -> list[BrickSpec]:
    items = f.items(node, "bricks", "one brick")
    if not items:
        return []
    if len(items) > scene_geometry.MAX_SCENE_BRICKS:
        f.add(node, f"a scene holds at most {scene_geometry.MAX_SCENE_BRICKS} bricks; this one "
                    f"lists {len(items)}")
        return []
    raws = [_read_brick(item, i, f) for i, item in enumerate(items)]
    heights = _resolve_z(raws, f)
    bricks: list[BrickSpec] = []
    positions: list[YMap] = []
    for r, zc in zip(raws, heights, strict=True):
        if r is None or None in (r.size, r.color, r.x, r.y, zc):
            continue
        assert r.size is not None and r.color is not None and r.x is not None and r.y is not None
        assert zc is not None
        bricks.append(BrickSpec(r.size, r.color, r.x, r.y, zc, r.yaw,
                                line=r.node.line, col=r.node.col))
        positions.append(r.node)
    if len(bricks) == len(raws):  # geometry checks only once every brick is readable
        named = [f"the brick at line {p.line}" for p in positions]
        for sp in scene_geometry.validate_bricks(bricks, name=lambda i: named[i]):
            f.add(positions[sp.bricks[-1]], sp.message)
    return bricks


# --------------------------------------------------------------------------- generate


def _generate(node: YNode, f: Fields) -> tuple[list[BrickSpec], dict[str, Any]]:
    if not isinstance(node, YMap):
        f.add(node, f"generate must be a mapping like {{n_bricks: 18, density: "
                    f"526.3, piled: 2, seed: 0}}, got {node.kind}")
        return [], {}
    f.keys(node, GENERATE_KEYS, "generate")
    before = len(f)
    pattern = f.choice(node.get("pattern"), PATTERNS, "pattern") or "clutter"
    args: dict[str, Any] = {}
    n = f.integer(node.get("n_bricks"), "n_bricks", lo=1,
                  hi=scene_geometry.MAX_GENERATED_BRICKS)
    seed = f.integer(node.get("seed"), "seed", lo=0)
    colors = f.choices(node.get("colors"), list(COLORS), "colour")
    if n is not None:
        args["n_bricks"] = n
    if seed is not None:
        args["seed"] = seed
    if colors is not None:
        args["colors"] = colors
    if pattern == "clutter":
        density = f.number(node.get("density"), "density (bricks/m²)")
        if density is not None and not 0 < density <= scene_geometry.MAX_GENERATED_DENSITY:
            f.add(node["density"], f"density must be in 0..{scene_geometry.MAX_GENERATED_DENSITY:g}"
                                   f" bricks/m² (the thesis' densest scene: 857.1), "
                                   f"got {density:g}")
        elif density is not None:
            args["density"] = density
        piled = f.integer(node.get("piled"), "piled", lo=0)
        if piled is not None:
            args["piled"] = piled
        yaw = f.choice(node.get("yaw"), list(scenes.YAW_MODES), "yaw mode")
        if yaw is not None:
            args["yaw"] = yaw
        sizes = f.choices(node.get("sizes"), list(BRICK_SIZES), "brick size")
        if sizes is not None:
            args["sizes"] = sizes
    else:
        for key in ("density", "piled", "yaw", "sizes"):
            if key in node:
                f.add(node.key_node(key), f"{key} does not apply to pattern pathological")
    if len(f) > before:
        return [], args
    try:
        if pattern == "clutter":
            bricks = scenes.generate_scene(**args)
        else:
            bricks = scenes.pathological_scene(**args)
    except ValueError as exc:
        f.add(node, f"cannot generate this scene: {exc}")
        return [], args
    # a generated scene is checked like a written one: a pattern that does not fit the
    # table is an error here, not bricks lost before the run starts
    problems = scene_geometry.validate_bricks(bricks)
    if problems:
        first = problems[0].message
        f.add(node, f"the generated scene is not valid ({len(problems)} problems; the first: "
                    f"{first}); lower n_bricks")
        return [], args
    return [scenes.with_line(b, node.line, node.col) for b in bricks], {"pattern": pattern, **args}


# --------------------------------------------------------------------------- public API


def load_scene_file(path: str | Path) -> Scene:
    """Read a scene file; raise :class:`SourceFileError` listing every problem."""
    file = read_scene_file(path, "a scene file", "bricks", TOP_KEYS, _bricks, _generate)
    sort_by = file.fields.choice(file.doc.get("sort_by"), SORT_KEYS, "sort_by")
    file.fields.check()
    return Scene(bricks=file.items, sort_by=sort_by, name=file.name, source=str(path),
                 generate=file.generate)


def resolve_scene(scene: str | Path | Scene | Sequence[BrickSpec] | None, seed: int = 0) -> Scene:
    """A :class:`Scene` from whatever a caller holds: a scene file path, a Scene, a
    list of bricks, or ``None`` for :func:`sim.scenes.default_scene` with ``seed``."""
    if scene is None:
        return Scene(scenes.default_scene(seed), name=f"default-{seed}",
                     generate={"pattern": "clutter", "n_bricks": 18, "density": 526.3,
                               "piled": 2, "seed": seed})
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, str | Path):
        return load_scene_file(scene)
    return Scene(list(scene), name="bricks")


def scene_to_yaml(scene: Scene | Sequence[BrickSpec], name: str | None = None) -> str:
    """The scene as a scene file with an explicit brick list (``on:`` for piled
    bricks); loading the text gives the same bricks to 0.1 mm and 0.1 degree."""
    bricks = scene.bricks if isinstance(scene, Scene) else list(scene)
    sort_by = scene.sort_by if isinstance(scene, Scene) else None
    name = name or (scene.name if isinstance(scene, Scene) else None)
    lines = []
    if name:
        lines.append(f"name: {name}")
    if sort_by:
        lines.append(f"sort_by: {sort_by}")
    lines.append(f"# occupancy density {scene_geometry.occupancy_density(bricks):.1f} bricks/m²; "
                 "x, y in metres, yaw in degrees")
    lines.append("bricks:")
    for i, b in enumerate(bricks):
        fields = [f"size: {b.size}", f"color: {b.color}", f"x: {b.x:.4f}", f"y: {b.y:.4f}"]
        deg = math.degrees(b.yaw) % 360.0
        if round(deg, 1) not in (0.0, 360.0):
            fields.append(f"yaw: {deg:.1f}")
        if scene_geometry.level(b) > 0:
            below = [j for j, o in enumerate(bricks)
                     if scene_geometry.level(o) == scene_geometry.level(b) - 1
                     and scene_geometry.footprint_gap(o, b) < 0]
            base = min(below, key=lambda j: (bricks[j].x - b.x) ** 2 + (bricks[j].y - b.y) ** 2,
                       default=None)
            fields.append(f"on: {base}" if base is not None else f"z: {b.z:.4f}")
        lines.append(f"  - {{{', '.join(fields)}}}  # {i}")
    return "\n".join(lines) + "\n"
