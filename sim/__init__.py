"""Simulated worlds: the pybullet tabletop and shelf with a Panda, the grid world, scenes.

Importing this package is cheap: :data:`PLUGIN` tells the registry which module
registers which world, so pybullet is imported only when a tree names a
pybullet world.
"""

PLUGIN = {
    "bt_clutter.sim.tabletop": {"world": ["tabletop"]},
    "bt_clutter.sim.grid_world": {"world": ["grid"]},
    "bt_clutter.sim.shelf": {"world": ["shelf"]},
    "bt_clutter.sim.contextual_grid": {"world": ["contextual_grid"]},
}
