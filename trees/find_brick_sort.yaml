tree: find_brick_sort
doc: |
  The baseline of trees/find_brick.yaml: sort everything until the described
  brick appears. It is the efficient sorter (trees/sort.yaml) that stops as soon
  as the robot has binned a brick it perceived with the description
  (described_binned): every pickable brick is picked into its bin, nearest the
  bins first, and regions where nothing is pickable are perturbed.
world:
  type: tabletop
  sort_by: $sort_by
  sleep_resting: true
  freeze_sorted: true
  ik_path_step: 0.02
  ik_iterations: 30
  find_color: $color
  find_size: $size
primitives:
  pick_drop: tabletop.pick_drop
  spread: tabletop.spread
  tumble: tabletop.tumble
  clear_view: tabletop.clear_view   # the arm home, out of the camera's view
params:
  color: red
  size: 2x4
  sort_by: color
  patience: 4
  max_rounds: 60
root:
  repeat_until:
    name: sort until the described brick is binned
    max: $max_rounds
    condition:
      selector:
        memory: false
        children:
          - described_binned: {color: $color, size: $size}
          - sequence:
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
              name: pick every pickable brick until the described one is binned
              items: pickable
              as: grasp
              child:
                selector:
                  memory: true
                  children:
                    - described_binned: {color: $color, size: $size}
                    - failure_is_success:
                        child:
                          primitive:
                            slot: pick_drop
                            target: grasp
                            return_home: false
                            transit_speed: 1.0
                            slow_height: 0.03
                            speed: 0.5
                            release_wait: 0.1
          # Checked before anything else runs: the next primitive (clear_view) would
          # replace the last pick's outcome that described_binned reads.
          - selector:
              name: stop once it is binned, else perturb where nothing is pickable
              memory: true
              children:
                - described_binned: {color: $color, size: $size}
                - sequence:
                    memory: true
                    children:
                      - primitive: {slot: clear_view}
                      - observe: {pipeline: tabletop}
                      - check_progress: {patience: $patience}
                      - list_pickable: {into: pickable}
                      - failure_is_success:
                          child:
                            sequence:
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
