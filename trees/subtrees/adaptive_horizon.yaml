tree: adaptive_horizon
doc: |
  Algorithm 1, lines 12-14, as a tree branch: after a planning step, keep its
  plan when it has gain (plan_ready), else raise the horizon by one (up to
  $max_horizon) so the enclosing "plan with gain" loop plans again. The
  enclosing tree sets the horizon back to H0 at the start of each iteration.
  Shared by explore.yaml (grid exploration) and shelf_search.yaml (shelf search);
  include it with remap {plan_ready: plan_ready, horizon: horizon} so it reads
  and raises the including tree's keys.
params:
  max_horizon: 12   # the horizon is never raised beyond this
inputs: [plan_ready, horizon]
root:
  selector:
    name: gain or longer horizon
    memory: true
    children:
      - condition: {key: plan_ready}
      - increment: {name: increase horizon, key: horizon, max: $max_horizon}
