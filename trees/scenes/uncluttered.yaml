# 18 isolated bricks: every region is uncluttered, naive and manipulation-aided
# sorting behave the same (thesis Fig. 2.14).
name: uncluttered
sort_by: color
# occupancy density 188.4 bricks/m²; x, y in metres, yaw in degrees
bricks:
  - {size: 2x4, color: red, x: 0.4125, y: -0.1560, yaw: 45.0}  # 0
  - {size: 2x2, color: green, x: 0.4111, y: -0.0910, yaw: 120.0}  # 1
  - {size: 2x2, color: blue, x: 0.4124, y: -0.0271, yaw: 90.0}  # 2
  - {size: 2x4, color: yellow, x: 0.4038, y: 0.0339}  # 3
  - {size: 2x2, color: red, x: 0.4040, y: 0.0947, yaw: 45.0}  # 4
  - {size: 2x2, color: green, x: 0.4166, y: 0.1565}  # 5
  - {size: 2x2, color: blue, x: 0.4954, y: -0.1562}  # 6
  - {size: 2x2, color: yellow, x: 0.5069, y: -0.0946, yaw: 45.0}  # 7
  - {size: 2x4, color: red, x: 0.5048, y: -0.0361, yaw: 30.0}  # 8
  - {size: 2x2, color: green, x: 0.5002, y: 0.0357, yaw: 45.0}  # 9
  - {size: 2x2, color: blue, x: 0.4972, y: 0.0970}  # 10
  - {size: 2x4, color: yellow, x: 0.4978, y: 0.1582}  # 11
  - {size: 2x2, color: red, x: 0.5830, y: -0.1568, yaw: 45.0}  # 12
  - {size: 2x4, color: green, x: 0.5994, y: -0.0988}  # 13
  - {size: 2x2, color: blue, x: 0.5934, y: -0.0340, yaw: 45.0}  # 14
  - {size: 2x2, color: yellow, x: 0.5932, y: 0.0283, yaw: 120.0}  # 15
  - {size: 2x4, color: red, x: 0.5969, y: 0.1004, yaw: 90.0}  # 16
  - {size: 2x2, color: green, x: 0.5884, y: 0.1632}  # 17
