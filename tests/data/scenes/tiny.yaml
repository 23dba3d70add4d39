# A tiny scene for unit tests: one 2 x 2 x 3 m block, four inspection points
# around it, small planner counts. Other tests rely on it: change with care.
missionplan: 1
name: tiny
origin: {lat: 45.4785, lon: 9.2272, alt: 122.0}
start: [-3.0, -3.0, 0.0]
ground: 0.0
vehicle:
  max_speed: 1.1
  clearance: 0.6
obstacles:
  - name: block
    box: {min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 3.0]}
inspection_points:
  - [-1.0, 1.0, 1.5]
  - [3.0, 1.0, 1.5]
  - [1.0, -1.0, 2.5]
  - {position: [1.0, 3.0, 2.0], yaw: 180.0, name: north-face}
planner:
  intermediate_points: 200
  edge_radius: 3.0
  global_intermediate_points: 200
  global_edge_radius: 8.0
  seed: 0
