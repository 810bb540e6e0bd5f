tree: push_one
doc: Observe the table, push brick 0 along +X with docs.push_x, observe again.
world: {type: tabletop, sleep_resting: true, ik_path_step: 0.02, ik_iterations: 30}
primitives: {push: arm_push:PushX}   # by import path: docs/examples on PYTHONPATH
blackboard: {brick: 0}
root:
  sequence:
    - observe: {pipeline: tabletop}
    - primitive: {slot: push, target: brick}
    - observe: {pipeline: tabletop}
