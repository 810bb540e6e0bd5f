"""bt-clutter: a behaviour-tree task executive for robots that manipulate clutter.

A task is a YAML tree file (see ``docs/tree-format.md``) loaded by
:mod:`bt_clutter.loader` into a py_trees tree whose leaves come from the
:mod:`bt_clutter.registry`. Worlds (pybullet tabletop, grid) and primitive
implementations plug in through the same registry.
"""

__version__ = "0.1.0"
