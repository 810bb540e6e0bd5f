"""The rerun viewer layouts (blueprints) that recordings of the simulated worlds open with.

Kept apart from :mod:`bt_clutter.sim.viewer` (which reads pybullet) so the grid
world's layout needs neither pybullet nor open3d.
"""

from __future__ import annotations

from typing import Any


def tabletop_blueprint() -> Any:
    """The tree beside the 3D scene and the camera, the event log across the bottom."""
    import rerun.blueprint as rrb

    from bt_clutter.recording import executive_views

    views = executive_views()
    scene = rrb.Spatial3DView(
        origin="world", name="scene (perceived regions and bricks; world/truth hidden)",
        contents=["+ $origin/**", "- /world/camera/depth"],
        overrides={"world/truth": rrb.EntityBehavior(visible=False),
                   "world/truth/grasps": rrb.EntityBehavior(visible=True)},
        eye_controls=rrb.EyeControls3D(position=(1.2, -0.95, 0.8),
                                       look_target=(0.42, -0.1, 0.12), eye_up=(0, 0, 1)),
        line_grid=rrb.LineGrid3D(visible=False),
    )
    camera = rrb.Spatial2DView(origin="world/camera", name="head camera",
                               contents=["$origin/rgb"])
    depth = rrb.Spatial2DView(origin="world/camera", name="depth", contents=["$origin/depth"])
    plots = rrb.Tabs(views["metrics"],
                     rrb.TimeSeriesView(origin="robot", name="arm (joints, gripper width)"),
                     name="plots")
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(views["tree"], scene, rrb.Vertical(rrb.Tabs(camera, depth), plots),
                           column_shares=[1.25, 1.75, 1.0]),
            views["events"], row_shares=[2.3, 1.0]),
        rrb.TimePanel(state="collapsed", play_state="following"),
        rrb.SelectionPanel(state="collapsed"), rrb.BlueprintPanel(state="collapsed"),
        auto_views=False,
    )


def grid_blueprint() -> Any:
    """Tree and events on the left; the true grid and the belief large on the right."""
    import rerun.blueprint as rrb

    from bt_clutter.recording import executive_views

    views = executive_views()
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(views["tree"], views["events"], row_shares=[3, 2]),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="world/grid/image", name="world (truth)"),
                    rrb.Spatial2DView(origin="world/belief", name="belief (what the robot knows)"),
                ),
                views["metrics"], row_shares=[3, 1]),
            column_shares=[1, 1],
        ),
        rrb.TimePanel(state="collapsed", play_state="following"), rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"), auto_views=False,
    )
