# Decoys: two objects in the target's red but another height (a tea box 4 cm taller, in
# plain view; a low box 4 cm lower, hidden behind the purple tea box), the target (a salt
# shaker, 0.04 x 0.04 x 0.10 m) hidden behind the yellow can. Perception tells the target
# by colour and size, so neither decoy may end the search.
name: decoy
objects:
  - {kind: can, color: yellow, x: 0.55, y: -0.06}
  - {kind: salt_shaker, target: true, x: 0.65, y: -0.075}
  - {kind: tea_box, color: red, x: 0.55, y: 0.09, yaw: -5}
  - {kind: tea_box, color: purple, x: 0.55, y: -0.22}
  - {shape: box, size: [0.05, 0.05, 0.06], color: red, x: 0.65, y: -0.23}
  - {kind: bottle, color: cyan, x: 0.56, y: 0.23}
  - {kind: pot, color: grey, x: 0.67, y: 0.12}
