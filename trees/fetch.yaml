tree: fetch
doc: |
  Search the shelf for the target, then fetch it to the holding tray (thesis 4.6's
  "seen and retrieved"). Runs the shipped shelf_search (included by name, keeping
  one tray slot free for the target, its planner told a fetch follows:
  fetch_weight $fetch_weight, a target sample a move reveals counts more when the hand's path to
  it is clear after the move, and a hidden one counts against a place in its path)
  until perception sees the target. Then clears
  the target's grasp path: plan_target_clearance takes the search planner's moves
  (picks, sideways pushes, removes to the tray, with the same placement rules) and
  the objective "the target's grasp path is clear" instead of "samples revealed" -
  of the valid moves of the objects standing in the front hand's path to the
  target (fingers, housing, wrist), the one leaving the fewest there, walling in
  none of the others there, a remove first, then the place farthest across from
  the target; a push counted 3 cm short of its plan (pushes land short), and
  progress the way a blocker still has to go sideways out of the path; while
  the tray holds anything, no place by it (the search too); places that wall in an object out of
  the path before a move that clears only part of it; an object in the path that
  cannot be moved now makes what hides or blocks it the next to clear; when no
  single move clears it, two moves ahead: a third object moved first to make
  room (planned on the belief predicted after it); a target seen only in part
  (hidden, or narrower than it is) is uncovered before "out of reach" is final.
  Each step observes, plans and executes one move,
  for at most $clear_steps steps (the last one finds the path clear); a move the
  robot refuses or fails re-plans (it is not planned again); a step with no move
  that helps fails with the planner's reason. Then removes the target ({object: target}) to the holding
  tray with shelf_search.remove, observes, and checks from what the robot senses
  that it has it: the gripper closed on an object of the target's width (and never
  opened on nothing while carrying it), and the shelf camera no longer sees the
  target on the shelf (the camera does not see the tray). Metrics:
  target_fetched (1 when that check passes: what the robot senses), and the
  world's ground truth target_on_tray (for experiments only).
world: {type: shelf, objects: 4, target_depth: 1}
primitives:
  relocate: shelf_search.relocate
  push: shelf_search.push
  remove: shelf_search.remove
  replace: shelf_search.replace
params:
  max_moves: 10         # the search's moves (executed or attempted) before giving up
  clear_steps: 8        # clearing steps (observe, plan, one move) before giving up; the
                        # last one only finds the path clear
  grasp_width: 0.074    # widest perceived box (m) to pick
  fetch_attempts: 2     # removes of the target tried (each after a fresh observation)
  keep_tray_slots: 1    # tray slots the search leaves free: the target's (and, at 2, one
                        # for clearing its path: a remove walls nothing in)
  fetch_weight: 1       # the search's objective: a sample it reveals counts 1 + this when
                        # the move also leaves the hand's path to it clear (0: the thesis')
blackboard: {target_clear: false}
root:
  sequence:
    name: search, clear the way, fetch
    memory: true
    children:
      - include:
          tree: shelf_search
          name: search until the target is seen
          params: {max_moves: $max_moves, grasp_width: $grasp_width,
                   keep_tray_slots: $keep_tray_slots, fetch_weight: $fetch_weight}
          remap: {belief: belief}   # the search's observations are this tree's belief
      - repeat_until:
          name: clear the target's grasp path
          max: $clear_steps
          condition: {condition: {name: path clear, key: target_clear}}
          child:
            sequence:
              name: one clearing step
              memory: true
              children:
                - observe: {pipeline: shelf}
                - plan_target_clearance: {max_grasp_width: $grasp_width}
                - failure_is_success:
                    name: a failed move re-plans   # (not planned again: plan_target_clearance)
                    child:
                      for_each:
                        name: execute the move
                        items: plan
                        as: move
                        child:
                          selector:
                            name: pick, remove or push
                            memory: true
                            children:
                              - sequence:
                                  memory: true
                                  children:
                                    - move_is: {kind: remove}
                                    - primitive: {slot: remove, target: move,
                                                  max_width: $grasp_width}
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
                                    - observe: {pipeline: shelf}
                                    - primitive: {slot: push, target: move}
      - retry:
          name: fetch the target
          attempts: $fetch_attempts
          child:
            sequence:
              memory: true
              children:
                - observe: {pipeline: shelf}
                - primitive: {slot: remove, target: {object: target}, max_width: $grasp_width}
      - observe: {pipeline: shelf}
      - target_fetched
