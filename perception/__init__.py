"""Perception: depth -> cloud -> table plane -> regions -> bricks -> states; grid views.

Importing this package is cheap: :data:`PLUGIN` tells the registry which module
registers which pipeline, so open3d is imported only when a tree observes with
a pipeline that needs it.
"""

PLUGIN = {
    "bt_clutter.perception.tabletop": {"perception": ["tabletop"]},
    "bt_clutter.perception.grid": {"perception": ["grid"]},
    "bt_clutter.perception.shelf": {"perception": ["shelf"]},
    "bt_clutter.perception.contextual": {"perception": ["contextual"]},
}
