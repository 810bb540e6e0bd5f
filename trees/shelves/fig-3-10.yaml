# Thesis Fig. 3.10: a scene of 5 objects, 4 visible and 1 hidden; the target (a salt
# shaker, 0.04 x 0.04 x 0.10 m) hidden behind the yellow can.
name: fig-3-10
objects:
  - {kind: can, color: yellow, x: 0.55, y: -0.06}
  - {kind: salt_shaker, target: true, x: 0.65, y: -0.075}
  - {kind: juice_box, color: white, x: 0.55, y: 0.09, yaw: -5}
  - {kind: tea_box, color: purple, x: 0.55, y: -0.22}
  - {kind: bottle, color: cyan, x: 0.56, y: 0.23}
  - {kind: pot, color: grey, x: 0.67, y: 0.12}
