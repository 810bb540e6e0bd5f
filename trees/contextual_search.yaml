tree: contextual_search
doc: |
  Contextual object search in clutter (thesis chapter 4, Algorithm 2). The
  robot looks for a hidden target object of a known category among objects it
  sees from the front, using a co-occurrence prior ($context) over which
  categories are placed near which. Each step observes (the belief: loopy BP
  on the prior's MRF given what was seen and categorized, with P_Y and H(Y)),
  then decides in a selector: the forced first categorization; the fewest
  moves revealing a cell whose P_Y exceeds $threshold; the categorize or move
  action of largest expected entropy reduction at the current horizon; a
  longer horizon (subtrees/horizon.yaml, shared with explore.yaml); and, when
  no horizon up to $max_horizon helps, revealing the likeliest cell. The
  chosen action runs through its slot (categorize, relocate, remove, replace);
  a relocation the gripper cannot make (blocked: an object too wide to grasp)
  falls back to the push slot, which moves the object sideways towards the
  destination with the thin edge-on hand. Ends with SUCCESS when the target is
  visible.
  Planners: contextual-sc (Algorithm 2 with one categorization per search, the
  reading of thesis 4.5 its results point to), contextual-sc-per-action (one
  object per categorize action, no limit per search), contextual-mc
  (categorize every visible object first), pomcp (pomdp-py's POMCP on the
  same prior: Gibbs particles, the same actions; $pomcp_simulations simulations
  per decision), move-only (reveal the most unknown cells), random. A categorization can be charged its time ($time_cost nats
  per second of the categorizer's answer time); 0 is the thesis' comparison.
  To run it on another world, rebind `world:` and the five primitive slots:
  `--world shelf` runs it unchanged on the pybullet shelf with the shelf's
  slots; the nodes read only the contextual belief its perception produces.
world: {type: contextual_grid, rows: 4, cols: 5, objects: 15, depth: 2, context: default}
primitives:
  categorize: categorize.oracle   # or categorize.cloud (appendix 4.7.2: latency, fees, votes)
  relocate: grid.relocate
  remove: contextual_grid.remove
  replace: contextual_grid.replace
  push: grid.relocate             # the relocate's fallback (on the grid a relocation is never refused)
params:
  planner: contextual-sc  # contextual-sc | contextual-sc-per-action | contextual-mc | pomcp | move-only | random
  context: default        # the prior the robot believes (a context file or shipped name)
  threshold: 0.5          # P_Y above which the likeliest cell is revealed directly
  max_horizon: 8          # longest horizon tried before the fallback
  target_outcome: false   # also score "the revealed object is the target" (not in the thesis)
  max_categorized: 0      # stop categorizing after this many objects (0: the planner's limit)
  time_cost: 0.0          # nats of H(Y) a second of categorizer time costs (0: the thesis)
  categorize_seconds: null  # seconds a categorization takes (null: the categorizer's model)
  pomcp_simulations: 50   # pomcp: POMCP simulations per decision (its decision-time budget)
  pomcp_particles: 64     # pomcp: Gibbs particles of its root belief
  max_steps: 300          # actions before giving up
blackboard: {horizon: 1, plan_ready: false, decision_ms: 0.0}
root:
  repeat_until:
    name: search until the target is visible
    max: $max_steps
    condition:
      sequence:
        memory: false
        children:
          - observe: {pipeline: contextual, context: $context}
          - target_visible: {}
    child:
      sequence:
        name: one step
        memory: true
        children:
          - set: {name: horizon 1, key: horizon, value: 1}
          - set: {key: plan_ready, value: false}
          - repeat_until:
              name: decide
              max: $max_horizon
              condition: {condition: {key: plan_ready}}
              child:
                selector:
                  name: first, threshold, gain, longer horizon, fallback
                  memory: true
                  children:
                    - plan_search: {name: first categorization, branch: first, planner: $planner}
                    - plan_search:
                        name: reveal the likeliest cell
                        branch: threshold
                        planner: $planner
                        threshold: $threshold
                    - plan_search:
                        name: best gain
                        branch: gain
                        planner: $planner
                        max_horizon: $max_horizon
                        target_outcome: $target_outcome
                        max_categorized: $max_categorized
                        time_cost: $time_cost
                        categorize_seconds: $categorize_seconds
                        pomcp_simulations: $pomcp_simulations
                        pomcp_particles: $pomcp_particles
                    - include:
                        file: subtrees/horizon.yaml
                        params: {max_horizon: $max_horizon}
                        remap: {plan_ready: plan_ready, horizon: horizon}  # this tree's keys
                    - plan_search:
                        name: no horizon helps
                        branch: fallback
                        planner: $planner
                        max_horizon: $max_horizon
                        target_outcome: $target_outcome
                        max_categorized: $max_categorized
                        time_cost: $time_cost
                        categorize_seconds: $categorize_seconds
          - failure_is_success:
              name: act (a failed action is re-planned)
              child:
                selector:
                  name: by kind
                  memory: true
                  children:
                    - sequence:
                        memory: true
                        children:
                          - condition: {key: action_kind, op: "==", value: categorize}
                          - primitive: {slot: categorize, target: action_target}
                          - learn_categories: {}
                    - sequence:
                        memory: true
                        children:
                          - condition: {key: action_kind, op: "==", value: relocate}
                          - selector:
                              name: relocate, else push
                              memory: true
                              children:
                                - primitive: {slot: relocate, target: action_target}
                                - sequence:
                                    name: push what cannot be grasped
                                    memory: true
                                    children:
                                      - condition: {key: last_failure, op: "==", value: blocked}
                                      - primitive: {slot: push, target: action_target}
                    - sequence:
                        memory: true
                        children:
                          - condition: {key: action_kind, op: "==", value: remove}
                          - primitive: {slot: remove, target: action_target}
                    - sequence:
                        memory: true
                        children:
                          - condition: {key: action_kind, op: "==", value: replace}
                          - primitive: {slot: replace, target: action_target}
