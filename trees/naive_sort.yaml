tree: naive_sort
doc: |
  The thesis' naive baseline (section 2.6): the same perception as the thesis'
  tree (trees/sort_thesis.yaml: no footprint splitting), but pick and drop
  every brick it sees, whatever the state of its region.
world: {type: tabletop, sort_by: $sort_by}
primitives:
  pick_drop: tabletop.pick_drop
params:
  sort_by: color
  patience: 4
  max_rounds: 60
root:
  repeat_until:
    name: sort until the table is clear
    max: $max_rounds
    condition:
      sequence:
        memory: false
        children:
          - observe: {pipeline: tabletop, split_bricks: false, support_rule: false}
          - table_clear: {}
    child:
      sequence:
        name: one round
        memory: true
        children:
          - check_progress: {patience: $patience}
          - list_bricks: {into: bricks}
          - for_each:
              name: pick every brick
              items: bricks
              as: brick
              child:
                failure_is_success:
                  child: {primitive: {slot: pick_drop, target: brick}}
