tree: sort_thesis
doc: |
  The thesis' manipulation-aided sorting, as published (chapter 2, Fig. 2.4; the
  tree trees/sort.yaml was before issue 9): observe, pick every
  isolated brick first, then perturb each remaining region by its state
  (cluttered -> spread; piled -> tumble along X, else along Y, else spread),
  re-observe, and repeat until the table is clear or no progress is possible.
  It perceives as the thesis' pipeline did (same-coloured bricks in contact are
  not split: split_bricks and support_rule off), so its decisions are the ones
  Table 2.1 was reproduced with.
world: {type: tabletop, sort_by: $sort_by}
primitives:
  pick_drop: tabletop.pick_drop
  spread: tabletop.spread
  tumble: tabletop.tumble
params:
  sort_by: color      # or: size
  patience: 4         # rounds without fewer bricks before "no progress possible"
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
          # Thesis 2.5.2: objects isolated by the last perturbation are sorted
          # before the next perturbation, so they cannot form new clutter.
          - list_bricks: {into: isolated, isolated_only: true}
          - for_each:
              name: pick isolated bricks
              items: isolated
              as: brick
              child:
                failure_is_success:
                  child: {primitive: {slot: pick_drop, target: brick}}
          - observe: {pipeline: tabletop, split_bricks: false, support_rule: false}
          # After the picks: a round whose perturbation isolated bricks is never
          # the one that gives up before picking them.
          - check_progress: {patience: $patience}
          - list_regions: {into: regions, states: [cluttered, piled]}
          - for_each:
              name: perturb each region
              items: regions
              as: region
              child:
                failure_is_success:
                  child:
                    selector:
                      name: by region state
                      memory: true
                      children:
                        - sequence:
                            memory: true
                            children:
                              - region_is: {state: cluttered}
                              - primitive: {slot: spread, target: region}
                        - sequence:
                            memory: true
                            children:
                              - region_is: {state: piled}
                              - selector:
                                  name: tumble X, else Y, else spread
                                  memory: true
                                  children:
                                    - primitive: {slot: tumble, target: region, axis: x}
                                    - primitive: {slot: tumble, target: region, axis: y}
                                    - primitive: {slot: spread, target: region}
                              # Thesis Fig. 2.12: a tumble followed by spreads. A big
                              # pile (more bricks than the spread's quadrant threshold)
                              # loses one brick per tumble; spreading it by quadrants
                              # in the same round takes it apart in fewer rounds.
                              - failure_is_success:
                                  child:
                                    sequence:
                                      memory: true
                                      children:
                                        - region_larger: {than: 6}
                                        - primitive: {slot: spread, target: region}
