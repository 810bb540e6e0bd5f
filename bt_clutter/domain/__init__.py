"""Neutral data types and a-priori facts that several layers share.

The simulator produces them, perception and planners consume them, and none
of those layers imports another to get them::

    sim  ──produces──>  domain  <──consumes──  perception, planners, primitives

* :mod:`~bt_clutter.domain.frames` — :class:`CameraFrame`, one rendered RGB-D image;
* :mod:`~bt_clutter.domain.duplo` — the brick palette, Duplo dimensions, :class:`BrickSpec`;
* :mod:`~bt_clutter.domain.tabletop` — the sorting table's layout known a priori;
* :mod:`~bt_clutter.domain.grid` — grid cells, :class:`GridView`, the planner's :class:`Knowledge`.

Nothing here imports pybullet, open3d or any other layer of the project.
"""
