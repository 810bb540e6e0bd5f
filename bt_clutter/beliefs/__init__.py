"""What the robot senses and believes: typed observations and belief dataclasses.

Worlds produce observations, perception folds them into beliefs, and planners,
primitives and task nodes read beliefs; none of those layers imports another
to get them::

    sim  ──observations──>  perception  ──beliefs──>  planners, primitives, tree nodes

Observations:

* :mod:`~bt_clutter.beliefs.frames` — :class:`CameraFrame`, one rendered RGB-D image;
* :mod:`~bt_clutter.beliefs.contextual_frame` — a shelf frame plus the contextual task;
* :mod:`~bt_clutter.beliefs.grid` — :class:`GridView`, one front view of a grid world.

Beliefs:

* :mod:`~bt_clutter.beliefs.table` — :class:`TableBelief` (bricks, regions, region states);
* :mod:`~bt_clutter.beliefs.shelf` — :class:`ShelfBelief` (object boxes, voxel belief, target);
* :mod:`~bt_clutter.beliefs.grid` — the exploration planner's :class:`Knowledge`;
* :mod:`~bt_clutter.beliefs.search_state`, :mod:`~bt_clutter.beliefs.contextual`,
  :mod:`~bt_clutter.beliefs.contextual_shelf` — contextual search: cells, categories
  and the MRF's inference over them (:mod:`~bt_clutter.beliefs.contextual_pictures`
  draws them as text).

Nothing here comes from a simulator's ground truth. Beliefs import only
:mod:`bt_clutter.domain` and the co-occurrence model (an import-linter contract).
"""
