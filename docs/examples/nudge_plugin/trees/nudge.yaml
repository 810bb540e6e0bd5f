tree: nudge_twice
doc: Nudge a box twice on the clock world; the second push goes further.
world: clock
primitives:
  nudge: nudge_plugin.nudge   # the registered name (the plugin is installed)
blackboard: {box: box 3}
root:
  sequence:
    - primitive: {name: first, slot: nudge, target: box}
    - primitive: {name: second, slot: nudge, target: box, distance: 0.1}
