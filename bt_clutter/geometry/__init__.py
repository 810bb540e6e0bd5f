"""Pure geometry the planners, primitives and perception decide with.

* :mod:`~bt_clutter.geometry.shelf` — lines of sight and occluder masks, support-plane
  rectangles and the :class:`FreeMap`, the front hand's grasp and push footprints,
  push poses and the :class:`FrontReach` table;
* :mod:`~bt_clutter.geometry.grasp` — top-down grasps of bricks checked against a cloud;
* :mod:`~bt_clutter.geometry.push_model` — the 2-D quasi-static push model of the table;
* :mod:`~bt_clutter.geometry.footprints` — brick footprints known a priori.

Functions of arrays and belief types, no world and no state: unit-tested
without a simulator. Imports only :mod:`bt_clutter.domain` and
:mod:`bt_clutter.beliefs` (an import-linter contract).
"""
