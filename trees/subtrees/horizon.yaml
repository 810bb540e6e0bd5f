tree: horizon
doc: |
  The adaptive planning horizon shared by explore.yaml (Algorithm 1, lines
  12-14) and contextual_search.yaml (Algorithm 2, lines 21-23): after a
  planning step, SUCCESS when its plan is ready; otherwise raise `horizon` by
  one and SUCCEED, so the including loop plans again one step further ahead.
  FAILURE when the horizon would exceed $max_horizon: no horizon helps.
  Include it with `remap: {plan_ready: plan_ready, horizon: horizon}`: the
  including tree's own keys (a target without a leading / is in its scope).
params:
  max_horizon: 12       # longest horizon worth trying
inputs: [plan_ready, horizon]
root:
  selector:
    name: plan ready or a longer horizon
    memory: true
    children:
      - condition: {key: plan_ready}
      - increment: {name: increase horizon, key: horizon, max: $max_horizon}
