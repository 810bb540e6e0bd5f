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

The file is read through :func:`bt_clutter.yamlsrc.load_yaml_file`, so every
problem carries ``FILE:LINE:COL``; all problems of a file (unknown names with a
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
from bt_clutter.sim import scenes
from bt_clutter.sim.scene_fields import check_keys as _check_keys
from bt_clutter.sim.scene_fields import read_choice as _name
from bt_clutter.sim.scene_fields import read_choices as _names
from bt_clutter.sim.scene_fields import read_integer as _integer
from bt_clutter.sim.scene_fields import read_number as _number
from bt_clutter.sim.scene_fields import suggest as _suggest
from bt_clutter.yamlsrc import (
    Problem,
    SourceFileError,
    YList,
    YMap,
    YNode,
    load_yaml_file,
)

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
        return scenes.occupancy_density(self.bricks)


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


def _read_brick(node: YNode, index: int, out: list[Problem]) -> _Raw | None:
    if not isinstance(node, YMap):
        out.append(node.problem(f"brick {index} must be a mapping like "
                                "{size: 2x2, color: red, x: 0.5, y: 0.0}, got " + node.kind))
        return None
    _check_keys(node, BRICK_KEYS, "a brick", out)
    for key in REQUIRED_BRICK_KEYS:
        if key not in node:
            out.append(node.problem(f"brick {index} is missing {key!r} ({BRICK_KEYS[key]})"))
    size = _name(node.get("size"), list(BRICK_SIZES), "brick size", out)
    color = _name(node.get("color"), list(COLORS), "colour", out)
    x = _number(node.get("x"), "x (metres)", out)
    y = _number(node.get("y"), "y (metres)", out)
    z = _number(node.get("z"), "z (metres)", out)
    yaw = _number(node.get("yaw"), "yaw (degrees)", out)
    if "z" in node and "on" in node:
        out.append(node.key_node("on").problem("give either z or on, not both"))
    ident = None
    if "id" in node:
        value = node["id"].plain()
        if isinstance(value, str) and value:
            ident = value
        else:
            out.append(node["id"].problem(f"id must be a name (text), got {value!r}"))
    return _Raw(node, size, color, x, y, z, math.radians(yaw or 0.0), node.get("on"), ident)


def _resolve_z(raws: list[_Raw | None], out: list[Problem]) -> list[float | None]:
    """Centre heights: given z, on top of another brick (``on:``), or on the table."""
    ids: dict[str, int] = {}
    for i, r in enumerate(raws):
        if r is not None and r.id is not None:
            if r.id in ids:
                out.append(r.node["id"].problem(f"id {r.id!r} is already used by brick {ids[r.id]}"))
            else:
                ids[r.id] = i
    below: dict[int, int] = {}
    for i, r in enumerate(raws):
        if r is None or r.on is None:
            continue
        value = r.on.plain()
        if isinstance(value, bool) or not isinstance(value, int | str):
            out.append(r.on.problem(f"on must be a brick index or id, got {value!r}"))
        elif isinstance(value, int):
            if not 0 <= value < len(raws):
                out.append(r.on.problem(f"on: {value} is not a brick index (bricks are numbered "
                                        f"0..{len(raws) - 1} in file order)"))
            elif value == i:
                out.append(r.on.problem("a brick cannot rest on itself"))
            else:
                below[i] = value
        elif value not in ids:
            out.append(r.on.problem(f"on: no brick has id {value!r}" + _suggest(value, list(ids))
                                    if ids else f"on: no brick has id {value!r}"))
        elif ids[value] == i:
            out.append(r.on.problem("a brick cannot rest on itself"))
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
                out.append(r.on.problem("bricks rest on each other in a cycle"))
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


def _bricks(node: YNode, out: list[Problem]) -> list[BrickSpec]:
    if not isinstance(node, YList):
        out.append(node.problem(f"bricks must be a list of bricks, got {node.kind}"))
        return []
    if not node.items:
        out.append(node.problem("bricks is empty; list at least one brick"))
        return []
    raws = [_read_brick(item, i, out) for i, item in enumerate(node.items)]
    heights = _resolve_z(raws, out)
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
        for sp in scenes.validate_bricks(bricks, name=lambda i: named[i]):
            out.append(positions[sp.bricks[-1]].problem(sp.message))
    return bricks


# --------------------------------------------------------------------------- generate


def _generate(node: YNode, out: list[Problem]) -> tuple[list[BrickSpec], dict[str, Any]]:
    if not isinstance(node, YMap):
        out.append(node.problem(f"generate must be a mapping like {{n_bricks: 18, density: "
                                f"526.3, piled: 2, seed: 0}}, got {node.kind}"))
        return [], {}
    _check_keys(node, GENERATE_KEYS, "generate", out)
    before = len(out)
    pattern = _name(node.get("pattern"), PATTERNS, "pattern", out) or "clutter"
    args: dict[str, Any] = {}
    n = _integer(node.get("n_bricks"), "n_bricks", out, minimum=1)
    seed = _integer(node.get("seed"), "seed", out)
    colors = _names(node.get("colors"), list(COLORS), "colour", out)
    if n is not None:
        args["n_bricks"] = n
    if seed is not None:
        args["seed"] = seed
    if colors is not None:
        args["colors"] = colors
    if pattern == "clutter":
        density = _number(node.get("density"), "density (bricks/m²)", out)
        if density is not None and density <= 0:
            out.append(node["density"].problem("density must be positive"))
        elif density is not None:
            args["density"] = density
        piled = _integer(node.get("piled"), "piled", out)
        if piled is not None:
            args["piled"] = piled
        yaw = _name(node.get("yaw"), list(scenes.YAW_MODES), "yaw mode", out)
        if yaw is not None:
            args["yaw"] = yaw
        sizes = _names(node.get("sizes"), list(BRICK_SIZES), "brick size", out)
        if sizes is not None:
            args["sizes"] = sizes
    else:
        for key in ("density", "piled", "yaw", "sizes"):
            if key in node:
                out.append(node.key_node(key).problem(f"{key} does not apply to pattern "
                                                      "pathological"))
    if len(out) > before:
        return [], args
    try:
        if pattern == "clutter":
            bricks = scenes.generate_scene(**args)
        else:
            bricks = scenes.pathological_scene(**args)
    except ValueError as exc:
        out.append(node.problem(f"cannot generate this scene: {exc}"))
        return [], args
    return [scenes.with_line(b, node.line, node.col) for b in bricks], {"pattern": pattern, **args}


# --------------------------------------------------------------------------- public API


def load_scene_file(path: str | Path) -> Scene:
    """Read a scene file; raise :class:`SourceFileError` listing every problem."""
    doc = load_yaml_file(path)
    out: list[Problem] = []
    if not isinstance(doc, YMap):
        raise SourceFileError([doc.problem(f"a scene file must be a mapping with bricks: or "
                                           f"generate:, got {doc.kind}")])
    _check_keys(doc, TOP_KEYS, "a scene file", out)
    name = Path(path).stem
    if "name" in doc:
        value = doc["name"].plain()
        if isinstance(value, str) and value:
            name = value
        else:
            out.append(doc["name"].problem(f"name must be text, got {value!r}"))
    sort_by = _name(doc.get("sort_by"), SORT_KEYS, "sort_by", out)
    bricks: list[BrickSpec] = []
    generated: dict[str, Any] | None = None
    if "bricks" in doc and "generate" in doc:
        out.append(doc.key_node("generate").problem("give either bricks or generate, not both"))
    elif "bricks" in doc:
        bricks = _bricks(doc["bricks"], out)
    elif "generate" in doc:
        bricks, generated = _generate(doc["generate"], out)
    else:
        out.append(doc.problem("a scene file needs bricks: (a list) or generate: (generator "
                               "parameters)"))
    if out:
        raise SourceFileError(out)
    return Scene(bricks=bricks, sort_by=sort_by, name=name, source=str(path), generate=generated)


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
    lines.append(f"# occupancy density {scenes.occupancy_density(bricks):.1f} bricks/m²; "
                 "x, y in metres, yaw in degrees")
    lines.append("bricks:")
    for i, b in enumerate(bricks):
        fields = [f"size: {b.size}", f"color: {b.color}", f"x: {b.x:.4f}", f"y: {b.y:.4f}"]
        deg = math.degrees(b.yaw) % 360.0
        if round(deg, 1) not in (0.0, 360.0):
            fields.append(f"yaw: {deg:.1f}")
        if scenes.level(b) > 0:
            below = [j for j, o in enumerate(bricks)
                     if scenes.level(o) == scenes.level(b) - 1
                     and scenes.footprint_gap(o, b) < 0]
            base = min(below, key=lambda j: (bricks[j].x - b.x) ** 2 + (bricks[j].y - b.y) ** 2,
                       default=None)
            fields.append(f"on: {base}" if base is not None else f"z: {b.z:.4f}")
        lines.append(f"  - {{{', '.join(fields)}}}  # {i}")
    return "\n".join(lines) + "\n"
