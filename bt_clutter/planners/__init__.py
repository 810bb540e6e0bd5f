"""Pure planners: search over beliefs, no world, no tree, no simulator.

* :mod:`bt_clutter.planners.exploration` — thesis Algorithm 1 (adaptive-horizon
  lookahead exploration of a grid), with the fixed-horizon and random baselines.
"""
