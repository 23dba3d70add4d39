# expect: obstacles
# message: must be a list
missionplan: 1
start: [-3.0, -3.0, 0.0]
ground: 0.0
vehicle:
  clearance: 0.6
obstacles:
    block: {box: {min: [0, 0, 0], max: [2, 2, 3]}}
inspection_points:
  - [-1.0, 1.0, 1.5]
  - [3.0, 1.0, 1.5]
