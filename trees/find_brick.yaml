tree: find_brick
doc: |
  Find and pick one described brick ("a red 2x4") that may be buried in a pile,
  leaving the other bricks where they are. Each round looks at the table: when
  perception shows a brick of that colour and size that a gripper can take
  (find_described, the grasp test of list_pickable), it is picked into its bin;
  otherwise the region most likely to hide it (covered matches, bricks of its
  colour, volume hidden under a pile: choose_hiding_perturbation) is spread or
  tumbled as the push model expects to be best there, and the robot looks again.
  It ends when the robot has binned a brick it perceived with the description
  (described_binned), when no region can hide one, or after max_rounds rounds.
  The baseline, sorting everything until the brick is binned, is
  trees/find_brick_sort.yaml.
# The sorter's faster physics (trees/sort.yaml); find_color/find_size only name the
# brick for the ground-truth metrics (found_and_binned, other_bricks_moved).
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
params:
  color: red          # the brick to find
  size: 2x4
  sort_by: color      # which bin it goes to: its colour's, or its size's
  max_rounds: 12
root:
  repeat_until:
    name: look until the described brick is binned
    max: $max_rounds
    condition: {described_binned: {color: $color, size: $size}}
    child:
      sequence:
        name: one round
        memory: true
        children:
          - observe: {pipeline: tabletop}
          - selector:
              name: pick it, else uncover it
              memory: true
              children:
                - sequence:
                    name: pick the described brick
                    memory: true
                    children:
                      - find_described: {color: $color, size: $size, into: grasp}
                      - failure_is_success:
                          child: {primitive: {slot: pick_drop, target: grasp}}
                - sequence:
                    name: perturb where it may hide
                    memory: true
                    children:
                      - choose_hiding_perturbation: {color: $color, size: $size}
                      - failure_is_success:
                          child:
                            selector:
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
