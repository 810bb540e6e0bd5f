"""The rerun viewer layouts (blueprints) that recordings of the simulated worlds open with.

Every layout holds the executive's panels (:func:`bt_clutter.recording.executive_views`:
the tree, the event log, the metrics by scale) and the world's own views:

* tabletop — the 3-D scene (arm, table, bins, perceived cloud, regions, bricks,
  the camera's frustum, the running primitive's plan), the head camera and depth;
* grid — the true grid and the belief as images, and the planned moves drawn
  over the grid's cells in a top view;
* contextual grid — the truth, the robot's knowledge of the cells, P_Y as a heat
  map and the chosen action, as images;
* shelf — the 3-D shelf (boards, tray and its records, arm, camera frustum,
  perceived boxes, voxel belief, target samples, the planned move as an arrow
  with its gain), the camera image and depth; the contextual shelf adds the MRF
  cells on the support and its P_Y, knowledge and action images.

Kept apart from :mod:`bt_clutter.sim.viewer` (which reads pybullet) so the grid
worlds' layouts need neither pybullet nor open3d. ``world/truth`` (ground truth)
is logged but hidden until toggled on.
"""

from __future__ import annotations

from typing import Any


def _camera_views() -> tuple[Any, Any]:
    import rerun.blueprint as rrb

    return (rrb.Spatial2DView(origin="world/camera", name="camera", contents=["$origin/rgb"]),
            rrb.Spatial2DView(origin="world/camera", name="depth", contents=["$origin/depth"]))


def tabletop_blueprint() -> Any:
    """The tree beside the 3D scene and the camera, the event log across the bottom."""
    import rerun.blueprint as rrb

    from bt_clutter.recording import executive_views, panels

    views = executive_views(("counts", "times", "samples"))
    scene = rrb.Spatial3DView(
        origin="world", name="scene (perceived regions and bricks; world/truth hidden)",
        contents=["+ $origin/**", "- /world/camera/depth"],
        overrides={"world/truth": rrb.EntityBehavior(visible=False),
                   "world/truth/grasps": rrb.EntityBehavior(visible=True)},
        eye_controls=rrb.EyeControls3D(position=(1.2, -0.95, 0.8),
                                       look_target=(0.42, -0.1, 0.12), eye_up=(0, 0, 1)),
        line_grid=rrb.LineGrid3D(visible=False),
    )
    camera, depth = _camera_views()
    plots = rrb.Tabs(*views["metrics"].contents,
                     rrb.TimeSeriesView(origin="robot", name="arm (joints, gripper width)"),
                     name="plots")
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(views["tree"], scene, rrb.Vertical(rrb.Tabs(camera, depth), plots),
                           column_shares=[1.25, 1.75, 1.0]),
            views["events"], row_shares=[2.3, 1.0]),
        *panels(), auto_views=False,
    )


def grid_blueprint(rows: int = 3, cols: int = 4) -> Any:
    """Tree and events on the left; the true grid, the belief and the plan on the right
    (the plan's view looks down on the ``rows`` x ``cols`` cells, back row at the top)."""
    import rerun.blueprint as rrb

    from bt_clutter.recording import executive_views, panels

    views = executive_views(("counts", "times", "gains"), plan_log=True)
    plan = rrb.Spatial3DView(
        origin="world", name="plan (moves over the cells)",
        contents=["+ /world/grid/cells", "+ /world/grid/objects", "+ /world/plan/**",
                  "+ /world/primitive/**", "- /world/plan/text", "- /world/primitive/plan"],
        eye_controls=rrb.EyeControls3D(position=((cols - 1) / 2, (rows - 1) / 2,
                                                 2.2 * max(rows, cols) + 2.0),
                                       look_target=((cols - 1) / 2, (rows - 1) / 2, 0.0),
                                       eye_up=(0, 1, 0)),
        line_grid=rrb.LineGrid3D(visible=False))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(views["tree"], views["events"], row_shares=[3, 2]),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="world/grid/image", name="world (truth)"),
                    rrb.Spatial2DView(origin="world/belief", name="belief (what the robot knows)"),
                    plan),
                views["metrics"], row_shares=[3, 1]),
            column_shares=[1, 1.3],
        ),
        *panels(), auto_views=False,
    )


def _contextual_views() -> list[Any]:
    """What the contextual belief logs, as images: the cells as the robot knows them,
    P_Y and the chosen action."""
    import rerun.blueprint as rrb

    return [rrb.Spatial2DView(origin="world/belief/grid", name="belief (cells, categories)"),
            rrb.Spatial2DView(origin="world/belief/p_y", name="P_Y (target, per cell)"),
            rrb.Spatial2DView(origin="world/plan/action", name="chosen action")]


def contextual_grid_blueprint() -> Any:
    """Tree and events on the left; truth, belief, P_Y and the action on the right."""
    import rerun.blueprint as rrb

    from bt_clutter.recording import executive_views, panels

    views = executive_views(("counts", "times", "gains"), plan_log=True)
    belief, p_y, action = _contextual_views()
    truth = rrb.Spatial2DView(origin="world/truth", name="world (truth)")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(views["tree"], views["events"], row_shares=[3, 2]),
            rrb.Vertical(rrb.Horizontal(belief, p_y), rrb.Horizontal(action, truth),
                         views["metrics"], row_shares=[2, 2, 1.5]),
            column_shares=[1, 1.3],
        ),
        *panels(), auto_views=False,
    )


def shelf_blueprint(contextual: bool = False) -> Any:
    """The tree beside the 3-D shelf, the camera (and, contextual, P_Y and the cells'
    images) and the metrics; the events and the planner's text across the bottom."""
    import rerun.blueprint as rrb

    from bt_clutter.recording import executive_views, panels

    views = executive_views(plan_log=True)
    scene = rrb.Spatial3DView(
        origin="world", name="shelf (perceived boxes, voxels, plan; world/truth hidden)",
        # The contextual belief's images have their own 2-D views: in 3-D they are errors.
        contents=["+ $origin/**", "- /world/camera/depth", "- /world/camera/rgb",
                  "- /world/belief/grid", "- /world/belief/p_y", "- /world/plan/action"],
        overrides={"world/truth": rrb.EntityBehavior(visible=False)},
        eye_controls=rrb.EyeControls3D(position=(-0.30, -0.55, 1.50),
                                       look_target=(0.62, 0.0, 0.70), eye_up=(0, 0, 1)),
        line_grid=rrb.LineGrid3D(visible=False),
    )
    camera, depth = _camera_views()
    side: list[Any] = [rrb.Tabs(camera, depth, name="camera")]
    if contextual:
        side.append(rrb.Tabs(*_contextual_views(), name="contextual belief"))
    side.append(views["metrics"])
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(views["tree"], scene, rrb.Vertical(*side),
                           column_shares=[1.1, 1.9, 1.0]),
            views["events"], row_shares=[2.3, 1.0]),
        *panels(), auto_views=False,
    )
