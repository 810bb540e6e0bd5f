"""Task-specific node types (sorting, exploration)."""

from bt_clutter.plugin_modules import import_submodules

import_submodules(__name__, ("sorting", "exploration"))
