# 18 bricks at 526.3 bricks/m² (thesis Fig. 2.17b), bricks touching, a small pile.
# Written by sim.scene_file.scene_to_yaml(sim.scenes.generate_scene(18, 526.3, 2, seed=1)).
name: cluttered
sort_by: color
# occupancy density 526.3 bricks/m²; x, y in metres, yaw in degrees
bricks:
  - {size: 2x2, color: green, x: 0.5638, y: -0.0522, yaw: 102.1}  # 0
  - {size: 2x2, color: red, x: 0.5275, y: -0.0561, yaw: 185.2}  # 1
  - {size: 2x2, color: green, x: 0.4503, y: -0.0496, yaw: 13.2}  # 2
  - {size: 2x4, color: green, x: 0.4572, y: -0.0822, yaw: 11.4}  # 3
  - {size: 2x2, color: blue, x: 0.4454, y: 0.0505, yaw: 135.2}  # 4
  - {size: 2x4, color: red, x: 0.5801, y: -0.0860, yaw: 4.1}  # 5
  - {size: 2x4, color: red, x: 0.5305, y: -0.0562, yaw: 19.2, on: 1}  # 6
  - {size: 2x4, color: yellow, x: 0.5878, y: 0.0413, yaw: 78.3}  # 7
  - {size: 2x4, color: yellow, x: 0.5777, y: -0.0101, yaw: 157.5}  # 8
  - {size: 2x2, color: blue, x: 0.5247, y: -0.0232, yaw: 184.4}  # 9
  - {size: 2x2, color: yellow, x: 0.4848, y: -0.0424, yaw: 98.7}  # 10
  - {size: 2x2, color: red, x: 0.4779, y: -0.0086, yaw: 182.2}  # 11
  - {size: 2x2, color: blue, x: 0.4411, y: -0.0166, yaw: 8.0}  # 12
  - {size: 2x2, color: blue, x: 0.5512, y: 0.0342, yaw: 173.9}  # 13
  - {size: 2x2, color: yellow, x: 0.5177, y: 0.0591, yaw: 87.4}  # 14
  - {size: 2x2, color: red, x: 0.5159, y: 0.0260, yaw: 178.5}  # 15
  - {size: 2x2, color: green, x: 0.4474, y: 0.0513, yaw: 4.2, on: 4}  # 16
  - {size: 2x4, color: green, x: 0.5117, y: 0.0316, yaw: 11.2, on: 15}  # 17
