tree: explore
doc: |
  Adaptive-horizon exploration in clutter (thesis chapter 3, Algorithm 1) on a
  grid world seen from the front. Each iteration observes, plans the move
  sequence that reveals the most unknown cells at horizon $h0, raises the
  horizon while no plan has gain (a selector branch, Algorithm 1 lines 12-14),
  executes the moves through the `relocate` slot observing after each one, and
  falls back to $h0. Ends with SUCCESS when every cell is known (or, with
  stop_when: target, when the target object has been seen) and with FAILURE
  "no valid moves" when no move is left, "no informative moves" when moves are
  left but no sequence of them can reveal anything. plan_length, observe,
  no_repeat and random_rule choose how Algorithm 1 is read (README: "Exploration
  as the thesis wrote it").
  Baselines: planner: fixed (with h0: 1) never raises the horizon;
  planner: random executes random valid sequences of h0 moves.
world: {type: grid, rows: 3, cols: 4, objects: 6, target: true}   # target: labels one object (used by stop_when: target)
primitives:
  relocate: grid.relocate
params:
  h0: 2                 # starting horizon H0
  planner: adaptive     # adaptive | fixed | random
  stop_when: explored   # explored | target (object search)
  max_horizon: 12       # longest horizon tried before "no valid moves"
  max_iterations: 200   # executed plans before giving up
  plan_length: shortest # shortest | exact (Algorithm 1 as written: exactly H moves)
  observe: after_each   # after_each | after_plan (look once after the plan, as the PR2)
  no_repeat: false      # the PR2 rule: no consecutive moves of one object in a plan
  random_rule: lively   # random baseline: lively | uniform (the thesis)
blackboard: {horizon: $h0, plan_ready: false, observe_mode: $observe}
root:
  repeat_until:
    name: explore until done
    max: $max_iterations
    condition:
      sequence:
        memory: false
        children:
          - observe: {pipeline: grid}
          - explored: {stop_when: $stop_when}
    child:
      sequence:
        name: one iteration
        memory: true
        children:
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
                    - plan_exploration: {planner: $planner, max_horizon: $max_horizon,
                                         plan_length: $plan_length, observe: $observe,
                                         no_repeat: $no_repeat, random_rule: $random_rule}
                    - include:
                        file: subtrees/horizon.yaml
                        params: {max_horizon: $max_horizon}
                        remap: {plan_ready: plan_ready, horizon: horizon}  # this tree's keys
          - for_each:
              name: execute the plan
              items: plan
              as: move
              child:
                sequence:
                  memory: true
                  children:
                    - primitive: {slot: relocate, target: move}
                    - selector:
                        name: look after the move, or only note it (observe after_plan)
                        memory: true
                        children:
                          - sequence:
                              memory: true
                              children:
                                - condition: {key: observe_mode, op: "==", value: after_each}
                                - observe: {pipeline: grid}
                          - observe: {pipeline: grid, look: false}
