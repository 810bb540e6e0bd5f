# The thesis' video (3.4.1): a salt shaker on a kitchen shelf with 3 other objects. The
# cereal box in front of it is too wide to grasp (pushed first); the can next to it is
# picked up and placed elsewhere.
name: thesis-video
objects:
  - {kind: cereal_box, color: blue, x: 0.545, y: 0.02}
  - {kind: can, color: yellow, x: 0.545, y: -0.17}
  - {kind: bottle, color: green, x: 0.55, y: 0.21}
  - {kind: salt_shaker, target: true, x: 0.66, y: 0.03, yaw: 20}
