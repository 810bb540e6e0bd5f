"""Shelf scene files: the objects a shelf search starts with, as YAML a person can write.

A file either lists its objects or asks the generator for them (every field and
the errors users see: ``docs/shelf-format.md``)::

    name: salt-behind-the-can
    objects:
      - {kind: cereal_box, color: blue, x: 0.42, y: -0.10}
      - {kind: can, color: green, x: 0.42, y: 0.10, yaw: 10}        # yaw in degrees
      - {kind: salt_shaker, target: true, x: 0.53, y: 0.12}
      - {shape: box, size: [0.05, 0.06, 0.15], color: yellow, x: 0.62, y: -0.02}

    generate: {objects: 5, target_depth: 1, hidden: 1, seed: 3}

Read through :func:`bt_clutter.yamlsrc.load_yaml_file` with the field checker
every file kind uses (:mod:`bt_clutter.file_fields`), so every
problem carries ``FILE:LINE:COL``; all problems of a file (unknown keys and
names with a "did you mean", wrong types, no or two targets, objects
overlapping, outside the shelf or too tall for it) come in one
:class:`~bt_clutter.yamlsrc.SourceFileError`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from bt_clutter.domain.shelf import SHELF_COLORS, TARGET
from bt_clutter.file_fields import Fields, read_scene_file
from bt_clutter.sim.shelf_scenes import (
    KINDS,
    SHAPES,
    ShelfObjectSpec,
    ShelfScene,
    generate_shelf_scene,
    validate_objects,
    with_line,
)
from bt_clutter.yamlsrc import YList, YMap, YNode

TOP_KEYS = {
    "name": "the scene's name (default: the file name without .yaml)",
    "objects": "the list of objects",
    "generate": "generator parameters instead of an object list",
}
OBJECT_KEYS = {
    "kind": "a catalogue object: " + ", ".join(KINDS),
    "shape": "box or cylinder (with size, instead of kind)",
    "size": "box: [x, y, height]; cylinder: [diameter, height] (metres, with shape)",
    "color": "the colour, one of " + ", ".join(SHELF_COLORS),
    "x": "x of the footprint's centre in metres (world frame, into the shelf)",
    "y": "y of the footprint's centre in metres (world frame)",
    "yaw": "rotation about the vertical axis in degrees",
    "target": "true for the searched object (exactly one)",
    "category": "a category name (for contextual search)",
    "mass": "kilograms",
}
GENERATE_KEYS = {
    "objects": "number of objects besides the target",
    "target_depth": "objects standing in front of the target in its column",
    "hidden": "objects standing behind another one",
    "large": "objects too wide to grasp (push only)",
    "seed": "random seed",
    "columns": "columns of the generator's grid (sectors of the camera's view)",
    "rows": "depth rows of the generator's grid",
}


def _size(node: YNode, shape: str | None, f: Fields) -> tuple[float, float, float] | None:
    want = 2 if shape == "cylinder" else 3
    form = "[diameter, height]" if shape == "cylinder" else "[x, y, height]"
    if not isinstance(node, YList) or len(node.items) != want:
        f.add(node, f"size of a {shape or 'box'} must be a list {form} in metres")
        return None
    values = [f.number(item, "a size") for item in node.items]
    if any(v is None for v in values):
        return None
    nums = [float(v) for v in values if v is not None]
    if min(nums) <= 0:
        f.add(node, f"every size must be positive, got {nums}")
        return None
    if shape == "cylinder":
        return nums[0], nums[0], nums[1]
    return nums[0], nums[1], nums[2]


def _read_object(node: YNode, index: int, f: Fields) -> ShelfObjectSpec | None:
    if not isinstance(node, YMap):
        f.add(node, f"object {index} must be a mapping like "
                    "{kind: can, color: green, x: 0.45, y: 0.0}, got " + node.kind)
        return None
    before = len(f)
    f.keys(node, OBJECT_KEYS, "an object")
    for key in ("x", "y"):
        if key not in node:
            f.add(node, f"object {index} is missing {key!r} ({OBJECT_KEYS[key]})")
    target = f.boolean(node.get("target"), "target") or False
    kind = f.choice(node.get("kind"), list(KINDS), "kind")
    shape = f.choice(node.get("shape"), list(SHAPES), "shape")
    if "kind" in node and ("shape" in node or "size" in node):
        f.add(node.key_node("kind"), "give either kind or shape and size, not both")
    elif "kind" not in node and ("shape" not in node or "size" not in node):
        f.add(node, f"object {index} needs kind (one of {', '.join(KINDS)}) or shape and size")
    size = _size(node["size"], shape, f) if "size" in node else None
    color = f.choice(node.get("color"), list(SHELF_COLORS), "colour")
    if color is None and "color" not in node:
        if target:
            color = TARGET.color_name
        else:
            f.add(node, f"object {index} is missing 'color' ({OBJECT_KEYS['color']})")
    x = f.number(node.get("x"), "x (metres)")
    y = f.number(node.get("y"), "y (metres)")
    yaw = f.number(node.get("yaw"), "yaw (degrees)") or 0.0
    category = f.text(node.get("category"), "category")
    mass = f.number(node.get("mass"), "mass (kg)")
    if mass is not None and mass <= 0:
        f.add(node["mass"], f"mass must be positive, got {mass}")
    if len(f) > before or x is None or y is None or color is None:
        return None
    if kind is not None:
        k = KINDS[kind]
        shape_s, size_s, cat, m = k.shape, k.size, k.category, k.mass
    else:
        assert shape is not None and size is not None
        shape_s, size_s, cat, m = shape, size, "", 0.15
    return ShelfObjectSpec(kind or "custom", shape_s, size_s, color, x, y, math.radians(yaw),
                           category or cat, target, mass if mass is not None else m,
                           node.line, node.col)


def _objects(node: YNode, f: Fields) -> list[ShelfObjectSpec]:
    items = f.items(node, "objects", "the target")
    if not items:
        return []
    objects = [_read_object(item, i, f) for i, item in enumerate(items)]
    if any(o is None for o in objects):
        return []
    specs = [o for o in objects if o is not None]
    names = [f"the object at line {o.line}" for o in specs]
    for problem in validate_objects(specs, name=lambda i: names[i]):
        where = items[problem.objects[-1]] if problem.objects else node
        f.add(where, problem.message)
    return specs


def _generate(node: YNode, f: Fields) -> tuple[list[ShelfObjectSpec], dict[str, Any]]:
    if not isinstance(node, YMap):
        f.add(node, "generate must be a mapping like {objects: 5, target_depth: 1, "
                    f"seed: 0}}, got {node.kind}")
        return [], {}
    f.keys(node, GENERATE_KEYS, "generate")
    names = {"objects": "n_objects", "target_depth": "target_depth", "hidden": "hidden",
             "large": "large", "seed": "seed", "columns": "columns", "rows": "rows"}
    minimum = {"columns": 1, "rows": 1}
    args: dict[str, Any] = {}
    before = len(f)
    for key, arg in names.items():
        value = f.integer(node.get(key), key, lo=minimum.get(key, 0))
        if value is not None:
            args[arg] = value
    if len(f) > before:
        return [], args
    try:
        scene = generate_shelf_scene(**args)
    except ValueError as exc:
        f.add(node, f"cannot generate this scene: {exc}")
        return [], args
    return [with_line(o, node.line, node.col) for o in scene.objects], dict(scene.generate or {})


def load_shelf_scene(path: str | Path) -> ShelfScene:
    """Read a shelf scene file; raise :class:`SourceFileError` listing every problem."""
    file = read_scene_file(path, "a shelf scene file", "objects", TOP_KEYS, _objects, _generate)
    file.fields.check()
    return ShelfScene(file.items, name=file.name, source=str(path), generate=file.generate)


def shelf_scene_to_yaml(scene: ShelfScene) -> str:
    """The scene as a scene file with an explicit object list (loads back to the same
    objects to 0.1 mm and 0.1 degree)."""
    lines = [f"name: {scene.name}"] if scene.name else []
    lines.append("# x, y in metres (world frame), yaw in degrees")
    lines.append("objects:")
    for o in scene.objects:
        if o.kind in KINDS:
            fields = [f"kind: {o.kind}"]
        elif o.shape == "cylinder":
            fields = ["shape: cylinder", f"size: [{o.size[0]:.4f}, {o.size[2]:.4f}]"]
        else:
            fields = ["shape: box", f"size: [{o.size[0]:.4f}, {o.size[1]:.4f}, {o.size[2]:.4f}]"]
        fields += [f"color: {o.color}", f"x: {o.x:.4f}", f"y: {o.y:.4f}"]
        deg = math.degrees(o.yaw)
        if abs(deg) >= 0.05:
            fields.append(f"yaw: {deg:.1f}")
        if o.target:
            fields.append("target: true")
        lines.append(f"  - {{{', '.join(fields)}}}")
    return "\n".join(lines) + "\n"
