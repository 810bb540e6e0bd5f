"""Simulated worlds: the pybullet tabletop with a Panda, the grid world, scenes.

Importing this package is cheap: :data:`PLUGIN` tells the registry which module
registers which world, so pybullet is imported only when a tree names a
pybullet world.
"""

PLUGIN = {
    "bt_clutter.sim.tabletop": {"world": ["tabletop"]},
    "bt_clutter.sim.grid_world": {"world": ["grid"]},
}
