"""Project node types: control flow on the sim clock, observe, primitive, py_trees built-ins."""

from bt_clutter.nodes import builtins, flow, observe, primitive_action  # noqa: F401  (register)
