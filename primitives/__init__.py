"""Manipulation primitives: one module each, grid and pybullet implementations."""

from bt_clutter.plugin_modules import import_submodules

import_submodules(__name__, ("pick_drop", "spread", "tumble", "grid_relocate"))
