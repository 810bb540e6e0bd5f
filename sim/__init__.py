"""Simulated worlds: the pybullet tabletop with a Panda, the grid world, scenes."""

from bt_clutter.plugin_modules import import_submodules

import_submodules(__name__, ("tabletop", "grid_world"))
