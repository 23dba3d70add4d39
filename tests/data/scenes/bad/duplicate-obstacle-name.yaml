# expect: obstacles[1].name
# message: duplicate obstacle name 'block'
missionplan: 1
start: [-3.0, -3.0, 0.0]
ground: 0.0
vehicle:
  clearance: 0.6
obstacles:
  - name: block
    box: {min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 3.0]}
  - name: block
    box: {min: [5.0, 5.0, 0.0], max: [6.0, 6.0, 3.0]}
inspection_points:
  - [-1.0, 1.0, 1.5]
  - [3.0, 1.0, 1.5]
