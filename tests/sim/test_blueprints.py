"""Every world opens on a layout that shows what its recordings hold.

Each world's blueprint is inspected directly (its views' kinds, origins and
contents), and a short recording of the world's shipped tree is read back:
every entity it logs under ``world/`` and ``metrics/`` must fall inside some
view of that layout, so nothing a run records is left out of the viewer.
"""

from __future__ import annotations

from typing import Any

import pytest
from rerun.chunk import RrdReader

from bt_clutter.runner import run_tree


def views(blueprint: Any) -> list[Any]:
    """The views of a blueprint, depth first."""
    found: list[Any] = []

    def walk(node: Any) -> None:
        if hasattr(node, "class_identifier"):
            found.append(node)
        for child in getattr(node, "contents", None) or []:
            if not isinstance(child, str):
                walk(child)

    walk(blueprint.root_container)
    return found


def shows(view: Any, entity: str) -> bool:
    """Whether ``view``'s contents take ``entity`` (rerun's query rules: ``+``/``-``
    entity paths, ``/**`` for a subtree, ``$origin``; an exclusion wins)."""
    origin = "/" + str(view.origin).strip("/")
    rules = view.contents if isinstance(view.contents, list) and view.contents else \
        ["+ $origin/**"]

    def match(rule: str) -> bool:
        path = rule.replace("$origin", origin).replace("//", "/")
        if path.endswith("/**"):
            root = path[:-3] or "/"
            return entity == root or entity.startswith(root.rstrip("/") + "/")
        return entity == path

    plus = [r[1:].strip() if r.startswith("+") else r.strip() for r in rules
            if not r.startswith("-")]
    minus = [r[1:].strip() for r in rules if r.startswith("-")]
    return any(match(r) for r in plus) and not any(match(r) for r in minus)


def recorded(tmp_path, tree: str, max_ticks: int, **kwargs: Any) -> tuple[set[str], Any]:
    """The entity paths of a short run of ``tree``, and its world's blueprint."""
    rrd = tmp_path / f"{tree}.rrd"
    seen: dict[str, Any] = {}

    def keep(tick: int, loaded: Any) -> None:
        seen.setdefault("world", loaded.ctx.run.world)

    run_tree(tree, record=rrd, max_ticks=max_ticks, on_tick=keep, seed=3, **kwargs)
    reader = RrdReader(str(rrd))
    assert reader.blueprints(), "the layout travels with the recording"
    paths = {str(chunk.entity_path) for chunk in reader.stream().to_chunks()}
    return paths, seen["world"].blueprint()


def kinds(blueprint: Any) -> set[tuple[str, str]]:
    return {(v.class_identifier, str(v.origin)) for v in views(blueprint)}


EXECUTIVE = {("TextDocument", "bt/tree"), ("TextDocument", "bt/blackboard"),
             ("TextLog", "/"), ("TimeSeries", "metrics/counts"), ("TimeSeries", "metrics/times")}

# world -> (tree, ticks, run options, views its layout must have)
WORLDS = {
    "grid": ("explore", 40, {}, {("2D", "world/grid/image"), ("2D", "world/belief"),
                                 ("3D", "world"), ("TimeSeries", "metrics/gains")}),
    "contextual_grid": ("contextual_search", 8, {}, {
        ("2D", "world/truth"), ("2D", "world/belief/grid"), ("2D", "world/belief/p_y"),
        ("2D", "world/plan/action"), ("TimeSeries", "metrics/gains")}),
    "shelf": ("shelf_search", 60, {}, {
        ("3D", "world"), ("2D", "world/camera"), ("TimeSeries", "metrics/gains"),
        ("TimeSeries", "metrics/samples")}),
    "contextual shelf": ("contextual_search", 40, {"world_type": "shelf"}, {
        ("3D", "world"), ("2D", "world/camera"), ("2D", "world/belief/p_y"),
        ("2D", "world/belief/grid"), ("2D", "world/plan/action"),
        ("TimeSeries", "metrics/gains")}),
    "tabletop": ("sort", 30, {}, {("3D", "world"), ("2D", "world/camera"),
                                  ("TimeSeries", "robot")}),
}


# Recorded but deliberately in no view: the contextual grid draws the chosen action as
# an image (world/plan/action); the generic primitive node's 3-D path and target points,
# in cell coordinates with no 3-D grid to stand on, would show nothing more.
NOT_SHOWN = {"contextual_grid": {"/world/primitive/path", "/world/primitive/target"}}


@pytest.mark.sim
@pytest.mark.parametrize("world", list(WORLDS))
def test_the_layout_shows_everything_the_world_records(world, tmp_path):
    tree, ticks, options, wanted = WORLDS[world]
    paths, blueprint = recorded(tmp_path, tree, ticks, **options)
    assert wanted | EXECUTIVE <= kinds(blueprint)
    hidden = sorted(p for p in paths if p.startswith(("/world/", "/metrics/", "/bt/"))
                    and p not in NOT_SHOWN.get(world, set())
                    and not any(shows(v, p) for v in views(blueprint)))
    assert not hidden, f"{world}: recorded but in no view: {hidden}"


@pytest.mark.sim
def test_the_shelf_layout_shows_camera_voxels_samples_plan_and_tray(tmp_path):
    paths, blueprint = recorded(tmp_path, "shelf_search", 60)
    assert {"/world/shelf/support", "/world/shelf/boards", "/world/tray", "/world/camera",
            "/world/camera/rgb", "/world/camera/depth", "/world/belief/objects",
            "/world/belief/voxels/hidden", "/world/belief/voxels/free",
            "/world/plan/target_samples", "/world/plan/move",
            "/world/arm/panda_hand"} <= paths
    scene = next(v for v in views(blueprint) if v.class_identifier == "3D")
    camera = [v for v in views(blueprint) if str(v.origin) == "world/camera"]
    assert shows(scene, "/world/belief/voxels/hidden") and not shows(scene, "/world/camera/rgb")
    assert {tuple(v.contents) for v in camera} == {("$origin/rgb",), ("$origin/depth",)}


def test_the_contextual_shelf_images_stay_out_of_the_3d_view():
    """A 2-D image in a 3-D view without a pinhole is an error report in the viewer."""
    from bt_clutter.sim.blueprints import shelf_blueprint

    scene = next(v for v in views(shelf_blueprint(contextual=True))
                 if v.class_identifier == "3D")
    for image in ("/world/belief/grid", "/world/belief/p_y", "/world/plan/action"):
        assert not shows(scene, image), image
    assert shows(scene, "/world/belief/cells") and shows(scene, "/world/plan/move")


def test_metrics_are_filed_by_scale():
    from bt_clutter.recording import metric_path

    assert metric_path("metrics/target_samples") == "metrics/samples/target_samples"
    assert metric_path("metrics/pushes") == "metrics/counts/pushes"
    assert metric_path("metrics/planning_ms") == "metrics/times/planning_ms"
    assert metric_path("metrics/entropy_y") == "metrics/gains/entropy_y"
    assert metric_path("metrics/p_y_max") == "metrics/gains/p_y_max"
    assert metric_path("world/camera") == "world/camera"
