"""Manipulation primitives: one module each, grid and pybullet implementations.

Importing this package is cheap: :data:`PLUGIN` tells the registry which module
registers which primitive; a module is imported when a tree binds it to a slot.
"""

PLUGIN = {
    "bt_clutter.primitives.pick_drop": {"primitive": ["panda.pick_drop"]},
    "bt_clutter.primitives.spread": {"primitive": ["panda.spread"]},
    "bt_clutter.primitives.tumble": {"primitive": ["panda.tumble"]},
    "bt_clutter.primitives.grid_relocate": {"primitive": ["grid.relocate"]},
    "bt_clutter.primitives.relocate": {"primitive": ["panda.relocate"]},
    "bt_clutter.primitives.push": {"primitive": ["panda.push"]},
    "bt_clutter.primitives.remove": {"primitive": ["panda.remove"]},
    "bt_clutter.primitives.replace": {"primitive": ["panda.replace"]},
    "bt_clutter.primitives.grid_remove": {"primitive": ["grid.remove"]},
    "bt_clutter.primitives.grid_replace": {"primitive": ["grid.replace"]},
    "bt_clutter.primitives.categorize": {"primitive": ["categorize.oracle", "categorize.cloud"]},
    "bt_clutter.primitives.contextual_shelf": {
        "primitive": ["shelf.relocate", "shelf.remove", "shelf.replace"]},
    "bt_clutter.primitives.shelf_categorize": {"primitive": ["shelf.categorize"]},
}
