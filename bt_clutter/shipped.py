"""The trees, scenes and grid worlds that ship with bt-clutter, found by name.

They are package data (``bt_clutter.trees``, the ``trees/`` folder of a clone),
so a name works from any directory, installed or not::

    tree_path("sort")           # .../bt_clutter/trees/sort.yaml
    tree_path("horizon")        # .../bt_clutter/trees/subtrees/horizon.yaml
    tree_path("trees/sort.yaml")  # an existing path is returned as it is
    scene_path("pathological")  # .../trees/scenes/pathological.yaml
"""

from __future__ import annotations

import re
from importlib.resources import files
from pathlib import Path

from bt_clutter.yamlsrc import did_you_mean


def trees_dir() -> Path:
    """The folder holding the shipped trees (``scenes/`` and ``grids/`` beside them)."""
    return Path(str(files("bt_clutter.trees")))


def shipped_trees() -> dict[str, Path]:
    """Name -> path of every shipped tree file, sorted by name."""
    return {p.stem: p for p in sorted(trees_dir().glob("*.yaml"))}


def shipped_subtrees() -> dict[str, Path]:
    """Name -> path of every shipped subtree (``trees/subtrees/``): trees meant to be
    included, found by name like the shipped trees (which win on a shared name)."""
    return {p.stem: p for p in sorted((trees_dir() / "subtrees").glob("*.yaml"))}


def shipped_tree_names() -> list[str]:
    """The names ``include: {tree: NAME}`` and ``bt-clutter run NAME`` accept."""
    return sorted({**shipped_subtrees(), **shipped_trees()})


def shipped_tree(name: str) -> Path:
    """The shipped tree or subtree called ``name``; FileNotFoundError with a "did you
    mean" and the shipped names otherwise."""
    found = {**shipped_subtrees(), **shipped_trees()}.get(name)
    if found is not None:
        return found
    known = shipped_tree_names()
    raise FileNotFoundError(f"no shipped tree named {name!r}{did_you_mean(name, known)}; "
                            f"shipped: {', '.join(known)}")


def _resolve(name: str | Path, folder: Path, what: str) -> Path:
    path = Path(name)
    if path.is_file() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    candidate = folder / f"{name}.yaml"
    if candidate.is_file():
        return candidate
    known = sorted(p.stem for p in folder.glob("*.yaml"))
    raise FileNotFoundError(f"no {what} file or shipped {what} named {str(name)!r}"
                            f"{did_you_mean(str(name), known)}; shipped: {', '.join(known)}")


def tree_path(name: str | Path) -> Path:
    """A tree file path, or the shipped tree (or subtree) called ``name`` (``sort`` ->
    ``sort.yaml``, ``horizon`` -> ``subtrees/horizon.yaml``)."""
    path = Path(name)
    if path.is_file() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    try:
        return shipped_tree(str(name))
    except FileNotFoundError:
        known = shipped_tree_names()
        raise FileNotFoundError(
            f"no tree file or shipped tree named {str(name)!r}{did_you_mean(str(name), known)}; "
            f"shipped: {', '.join(known)}") from None


def scene_path(name: str | Path) -> Path:
    """A scene/grid file path, or the shipped scene or grid world called ``name``."""
    path = Path(name)
    for folder in (trees_dir() / "scenes", trees_dir() / "grids"):
        if not path.is_file() and (folder / f"{name}.yaml").is_file():
            return folder / f"{name}.yaml"
    return _resolve(name, trees_dir() / "scenes", "scene")


def tree_summary(path: Path, width: int = 90) -> str:
    """The first sentence of a tree file's ``doc:`` (read without loading the tree)."""
    import yaml

    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return ""
    text = str(doc.get("doc") or "") if isinstance(doc, dict) else ""
    paragraph = " ".join(text.strip().split("\n\n")[0].split())
    sentence = re.split(r"(?<=\.)\s+(?=[A-Z])", paragraph)[0]
    if len(sentence) <= width:
        return sentence
    return sentence[: width - 3].rsplit(" ", 1)[0] + "..."
