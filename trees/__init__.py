"""The task trees that ship with bt-clutter, installed as package data.

Find them by name with :func:`bt_clutter.shipped.tree_path` (``sort`` ->
``trees/sort.yaml``); the scene and grid files beside them live in
``scenes/`` and ``grids/``.
"""
