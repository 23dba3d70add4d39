# expect: origin.lat
# message: [-90, 90]
missionplan: 1
start: [-3.0, -3.0, 0.0]
ground: 0.0
vehicle:
  clearance: 0.6
obstacles:
  - name: block
    box: {min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 3.0]}
inspection_points:
  - [-1.0, 1.0, 1.5]
  - [3.0, 1.0, 1.5]
origin: {lat: 95.0, lon: 9.2, alt: 120.0}
