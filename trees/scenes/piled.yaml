# 18 bricks at 857.1 bricks/m² (thesis Fig. 2.17c): piles up to three bricks high.
# Written by sim.scene_file.scene_to_yaml(sim.scenes.generate_scene(18, 857.1, 4, seed=2)).
name: piled
sort_by: color
# occupancy density 857.1 bricks/m²; x, y in metres, yaw in degrees
bricks:
  - {size: 2x2, color: red, x: 0.5418, y: 0.0723, yaw: 94.8}  # 0
  - {size: 2x4, color: red, x: 0.4737, y: 0.0110, yaw: 99.1, on: 16}  # 1
  - {size: 2x4, color: green, x: 0.4478, y: -0.0273, yaw: 105.7}  # 2
  - {size: 2x4, color: green, x: 0.4575, y: 0.0713, yaw: 4.6}  # 3
  - {size: 2x4, color: green, x: 0.4727, y: 0.0137, yaw: 83.8, on: 1}  # 4
  - {size: 2x2, color: blue, x: 0.5328, y: 0.0424, yaw: 123.5, on: 15}  # 5
  - {size: 2x2, color: blue, x: 0.4461, y: 0.0630, yaw: 154.7, on: 3}  # 6
  - {size: 2x4, color: green, x: 0.5278, y: 0.0382, yaw: 1.7}  # 7
  - {size: 2x2, color: red, x: 0.4765, y: 0.0378, yaw: 87.3}  # 8
  - {size: 2x4, color: green, x: 0.5241, y: -0.0349, yaw: 150.0}  # 9
  - {size: 2x2, color: blue, x: 0.5373, y: -0.0013, yaw: 73.7, on: 11}  # 10
  - {size: 2x2, color: yellow, x: 0.5411, y: 0.0045, yaw: 93.4}  # 11
  - {size: 2x2, color: red, x: 0.5187, y: -0.0403, yaw: 23.6, on: 17}  # 12
  - {size: 2x2, color: blue, x: 0.4412, y: -0.0251, yaw: 175.9, on: 2}  # 13
  - {size: 2x2, color: red, x: 0.4412, y: 0.0306, yaw: 174.4}  # 14
  - {size: 2x2, color: yellow, x: 0.5334, y: 0.0445, yaw: 94.1, on: 7}  # 15
  - {size: 2x2, color: yellow, x: 0.4775, y: 0.0045, yaw: 179.0}  # 16
  - {size: 2x2, color: yellow, x: 0.5161, y: -0.0347, yaw: 162.2, on: 9}  # 17
