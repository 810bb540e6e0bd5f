"""``bt-clutter validate``: every kind of file the project reads, each checked by its
own rules, every problem as ``FILE:LINE:COL: message``.

The kind is told by a file's top-level keys (or its folder: ``shelves/``,
``contexts/``...; :func:`bt_clutter.loading.source.file_kind`), or given with
``--kind``: a tree (loaded as ``run`` loads it), a tabletop scene, a grid, a shelf
scene or a context file.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from bt_clutter.loading.source import KIND_NAMES, file_kind
from bt_clutter.shipped import tree_path, trees_dir
from bt_clutter.yamlsrc import Problem, SourceFileError, did_you_mean, load_yaml_file

KINDS = tuple(KIND_NAMES)  # tree, scene, grid, shelf, context


def plural(n: int, stem: str, one: str = "", many: str = "s") -> str:
    return f"{n} {stem}" + (one if n == 1 else many)


def _scene(path: Path) -> str:
    from bt_clutter.sim.scene_file import load_scene_file

    scene = load_scene_file(path)
    return f"tabletop scene file {scene.name!r}, {plural(len(scene.bricks), 'brick')}"


def _grid(path: Path) -> str:
    from bt_clutter.sim.grid_file import load_grid_file

    grid = load_grid_file(path)
    return (f"grid file {grid.name!r}, {grid.rows}x{grid.cols}, "
            f"{plural(len(grid.objects), 'object')}")


def _shelf(path: Path) -> str:
    from bt_clutter.sim.shelf_scene_file import load_shelf_scene

    scene = load_shelf_scene(path)
    target = sum(1 for o in scene.objects if o.target)
    return (f"shelf scene file {scene.name!r}, {plural(len(scene.objects) - target, 'object')}"
            + (" and the target" if target else ""))


def _context(path: Path) -> str:
    from bt_clutter.cooccurrence.context_file import parse_context

    model = parse_context(load_yaml_file(path))
    return (f"context file {model.name or path.stem!r}, "
            f"{plural(len(model.categories), 'categor', 'y', 'ies')}, {plural(len(model.groups), 'group')}")


CHECKS: dict[str, Callable[[Path], str]] = {"scene": _scene, "grid": _grid, "shelf": _shelf,
                                            "context": _context}


FOLDERS = {"scene": "scenes", "grid": "grids", "shelf": "shelves", "context": "contexts"}


def resolve(name: str, kind: str | None) -> Path:
    """The file ``name`` names: a path, a shipped tree's name, or a shipped scene,
    grid, shelf scene or context's name (of ``kind``, when given)."""
    path = Path(name)
    if path.is_file() or len(path.parts) > 1 or path.suffix:
        return path
    if kind in (None, "tree"):
        try:
            return tree_path(name)
        except FileNotFoundError:
            if kind == "tree":
                raise
    kinds = [kind] if kind is not None else list(FOLDERS)
    for each in kinds:
        candidate = trees_dir() / FOLDERS[each] / f"{name}.yaml"
        if candidate.is_file():
            return candidate
    known = sorted({p.stem for each in kinds for p in (trees_dir() / FOLDERS[each]).glob("*.yaml")}
                   | (set() if kind else {p.stem for p in trees_dir().glob("*.yaml")}))
    raise FileNotFoundError(f"no file or shipped file named {name!r}"
                            f"{did_you_mean(name, known)}; shipped: {', '.join(known)}")


def validate_file(name: str, kind: str | None, *, primitives: Mapping[str, str],
                  world: str | None, world_params: Mapping[str, Any]) -> str:
    """One file's one-line description; raises SourceFileError (or FileNotFoundError)."""
    path = resolve(name, kind)
    if not path.is_file():
        raise SourceFileError([Problem(str(path), 1, 1, f"no such file: {path}")])
    if kind is None:
        kind = file_kind(load_yaml_file(path), path) or "tree"
    if kind != "tree":
        return CHECKS[kind](path)
    from bt_clutter.loader import load_tree

    loaded = load_tree(path, primitives=dict(primitives), world=world,
                       world_params=dict(world_params))
    rebound = "" if not world else (f", world {loaded.world_type}: " + ", ".join(
        f"{slot}={impl}" for slot, impl in loaded.bindings.items()))
    return f"{plural(loaded.node_count, 'node')}, tree {loaded.name!r}{rebound}"
