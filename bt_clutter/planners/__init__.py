"""Pure planners: search over beliefs, no world, no tree, no simulator.

* :mod:`bt_clutter.planners.exploration` — thesis Algorithm 1 (adaptive-horizon
  lookahead exploration of a grid), with the fixed-horizon and random baselines;
* :mod:`bt_clutter.planners.shelf` — interactive object search on the shelf (thesis 3.4);
* :mod:`bt_clutter.planners.contextual` — contextual object search (thesis 4.4-4.5);
* :mod:`bt_clutter.planners.push_prediction` — what the table looks like after a push.
"""
