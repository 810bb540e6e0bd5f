"""Perception: depth -> cloud -> table plane -> regions -> bricks -> states; grid views."""

from bt_clutter.plugin_modules import import_submodules

import_submodules(__name__, ("tabletop", "grid"))
