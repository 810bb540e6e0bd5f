tree: sort
doc: |
  Efficient manipulation-aided sorting: the thesis' loop (chapter 2, Fig. 2.4),
  spending perturbations only where they help. Each round picks every brick a
  gripper can already take, whatever its region's state (grasp feasibility
  from the cloud: list_pickable), one after the other without going home in
  between; then, on a fresh observation, perturbs one region where nothing is
  pickable, with the spread or tumble the push model expects to leave most
  bricks pickable (choose_perturbation). A tumble that cannot be executed falls
  back to the thesis' spread. The thesis' tree is trees/sort_thesis.yaml.
# The tabletop's faster physics (sim/tabletop.py): resting bricks sleep after
# 0.3 s, sorted bricks become static, IK samples every 2 cm with 30 iterations.
# Measured with this tree in the README (Sorting, Benchmarks); the thesis' tree
# keeps the default physics its Table 2.1 figures were reproduced with.
world:
  type: tabletop
  sort_by: $sort_by
  sleep_resting: true
  freeze_sorted: true
  ik_path_step: 0.02
  ik_iterations: 30
primitives:
  pick_drop: tabletop.pick_drop
  spread: tabletop.spread
  tumble: tabletop.tumble
  clear_view: tabletop.clear_view   # the arm home, out of the camera's view
params:
  sort_by: color      # or: size
  patience: 4         # rounds without progress before "no progress possible"
  max_rounds: 60
root:
  repeat_until:
    name: sort until the table is clear
    max: $max_rounds
    condition:
      sequence:
        memory: false
        children:
          - observe: {pipeline: tabletop}
          - table_clear: {}
    child:
      sequence:
        name: one round
        memory: true
        children:
          - list_pickable: {into: pickable}
          - for_each:
              name: pick every pickable brick
              items: pickable
              as: grasp
              child:
                failure_is_success:
                  child:
                    primitive:
                      slot: pick_drop
                      target: grasp
                      return_home: false
                      transit_speed: 1.0
                      slow_height: 0.03
                      speed: 0.5
                      release_wait: 0.1
          - primitive: {slot: clear_view}
          - observe: {pipeline: tabletop}
          - check_progress: {patience: $patience}
          - list_pickable: {into: pickable}
          - failure_is_success:
              child:
                sequence:
                  name: perturb where nothing is pickable
                  memory: true
                  children:
                    - choose_perturbation: {}
                    - selector:
                        name: the chosen perturbation, else the thesis' spread
                        memory: true
                        children:
                          - sequence:
                              memory: true
                              children:
                                - condition: {key: perturbation_kind, op: "==", value: spread}
                                - primitive: {slot: spread, target: perturbation, speed: 0.4}
                          - sequence:
                              memory: true
                              children:
                                - condition: {key: perturbation_kind, op: "==", value: tumble}
                                - primitive: {slot: tumble, target: perturbation, speed: 0.4}
                          - primitive: {slot: spread, target: perturbation, speed: 0.4}
