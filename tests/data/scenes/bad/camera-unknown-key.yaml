# expect: camera.pitch
# message: did you mean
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
camera: {pitch: -30}
