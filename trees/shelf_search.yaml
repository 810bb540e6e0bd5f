tree: shelf_search
doc: |
  Interactive object search on a shelf (thesis 3.4, Fig. 3.9). Each iteration
  observes (support plane, object boxes, voxel belief kept across moves), plans
  the moves that reveal the most target-pose samples at horizon $h0, raises the
  horizon while no plan has gain (the adaptive-horizon branch shared with
  explore.yaml), executes the moves one by one - a front pick-and-place, a
  remove to the holding tray beside the shelf (while it has a free slot; tray:
  false keeps the thesis' pick / push only), a replace of a tray object onto a
  free shelf pose (with the tray full: it frees the slot the next move's remove
  needs), or a sideways push for an object
  too wide to grasp; a failed pick or remove falls back to a push where there
  is room - observing after each (a move the robot refused or failed -
  unreachable, collision, blocked, or slipped with its object where it stood -
  is not planned again), and falls back to $h0. A
  failed move, or an object that did not land where planned (slipped), ends
  the iteration: the next one re-plans on a fresh observation.
  Ends with SUCCESS when perception sees the target (by its size and colour),
  with FAILURE "target not here" when no hidden space can still hold it, "no
  valid moves" when nothing can reveal any, or when $max_moves moves are spent.
  Baselines: planner: greedy (horizon 1, never raised); planner: random (one
  random valid move per iteration).
world: {type: shelf, objects: 4, target_depth: 1}
primitives:
  relocate: shelf_search.relocate
  push: shelf_search.push
  remove: shelf_search.remove
  replace: shelf_search.replace
params:
  h0: 1                 # starting horizon H0
  planner: adaptive     # adaptive | greedy | random
  max_horizon: 2        # longest horizon tried before "no valid moves"
  max_moves: 10         # moves (executed or attempted) before giving up
  k_t: 20000            # target-pose samples
  k_v: 50               # destinations per object
  min_gain: 0.10        # adaptive: a plan revealing less (fraction of samples) raises the horizon
  tray: true            # also plan removes to the holding tray (false: the thesis' pick / push)
  keep_tray_slots: 0    # tray slots no remove of the search uses (fetch.yaml keeps one)
  grasp_width: 0.074    # widest perceived box (m) to pick (0.068: the hand's opening less 12 mm)
  keep_hidden_movable: true     # a place never hides or blocks an object hidden now either
  keep_pushes_reversible: true  # a push the hand cannot undo (against a wall): last resort
  object_clearance: 0.025       # kept (m) between a place and other boxes (closer: merged)
  sight_margin: 0.015           # a place keeps this (m) off the sight lines to others' face edges
  thesis_last_resort: true      # before giving up, plan with the thesis' destination rules only
  seen_free_stays_free: true    # no target pose in space seen free, also under a box put there
  fetch_weight: 0               # a fetch follows (fetch.yaml: 1): samples revealed with a clear grasp path count 1 + this
blackboard: {horizon: $h0, plan_ready: false, moves: 0}
root:
  repeat_until:
    name: search until the target is seen
    max: $max_moves
    condition:
      sequence:
        memory: false
        children:
          - observe: {pipeline: shelf}
          - target_found
    child:
      sequence:
        name: one iteration
        memory: true
        children:
          - condition: {name: moves left, key: moves, op: "<", value: $max_moves}
          - set: {name: fall back to H0, key: horizon, value: $h0}
          - set: {key: plan_ready, value: false}
          - repeat_until:
              name: plan with gain
              max: $max_horizon
              condition: {condition: {key: plan_ready}}
              child:
                sequence:
                  memory: true
                  children:
                    - plan_shelf_search: {planner: $planner, max_horizon: $max_horizon,
                                          k_t: $k_t, k_v: $k_v, min_gain: $min_gain,
                                          tray: $tray, keep_tray_slots: $keep_tray_slots,
                                          max_grasp_width: $grasp_width,
                                          keep_hidden_movable: $keep_hidden_movable,
                                          keep_pushes_reversible: $keep_pushes_reversible,
                                          thesis_last_resort: $thesis_last_resort,
                                          seen_free_stays_free: $seen_free_stays_free,
                                          object_clearance: $object_clearance,
                                          sight_margin: $sight_margin,
                                          fetch_weight: $fetch_weight}
                    - include:
                        file: subtrees/horizon.yaml
                        params: {max_horizon: $max_horizon}
                        remap: {plan_ready: plan_ready, horizon: horizon}  # this tree's keys
          - failure_is_success:
              name: a failed move re-plans
              child:
                for_each:
                  name: execute the plan
                  items: plan
                  as: move
                  child:
                    sequence:
                      memory: true
                      children:
                        - condition: {name: moves left, key: moves, op: "<", value: $max_moves}
                        - increment: {name: count the move, key: moves}
                        - selector:
                            name: pick, remove, replace or push
                            memory: true
                            children:
                              - sequence:
                                  memory: true
                                  children:
                                    - move_is: {kind: replace}
                                    - primitive: {slot: replace, target: move,
                                                  max_width: $grasp_width}
                              - sequence:
                                  memory: true
                                  children:
                                    - move_is: {kind: remove}
                                    - primitive: {slot: remove, target: move, max_width: $grasp_width}
                              - sequence:
                                  memory: true
                                  children:
                                    - move_is: {kind: pick}
                                    - primitive: {slot: relocate, target: move,
                                                  max_width: $grasp_width}
                              - sequence:
                                  name: push (planned, or where a pick failed)
                                  memory: true
                                  children:
                                    - inverter:
                                        name: a replace has nothing to push
                                        child: {move_is: {kind: replace}}
                                    - observe: {pipeline: shelf}
                                    - primitive: {slot: push, target: move}
                        - observe: {pipeline: shelf}
                        - move_landed
                        - inverter:
                            name: stop once the target is seen
                            child: target_found
