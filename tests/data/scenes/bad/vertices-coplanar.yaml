# expect: obstacles[slab].vertices
# message: volume
missionplan: 1
start: [-3.0, -3.0, 0.0]
ground: 0.0
vehicle:
  clearance: 0.6
obstacles:
  - name: block
    box: {min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 3.0]}
  - name: slab
    vertices: [[5, 5, 1], [8, 5, 1], [8, 8, 1], [5, 8, 1], [6, 6, 1]]
inspection_points:
  - [-1.0, 1.0, 1.5]
  - [3.0, 1.0, 1.5]
