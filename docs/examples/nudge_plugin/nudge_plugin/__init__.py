"""A bt-clutter plugin: primitives registered through the ``bt_clutter.plugins`` entry point."""
