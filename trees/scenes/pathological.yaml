# Thesis Fig. 2.19: bricks packed side by side, 1.5 mm apart, tops level, so
# the depth image shows one flat slab and naive grasps find no room for fingers.
name: pathological
sort_by: color
generate:
  pattern: pathological
  n_bricks: 18
  seed: 0
