# A world for a 10 m × 6 m room (see the README section "The simulator").
seed: 42
start: {x: 1.0, y: 1.0}            # yaw defaults to 0
dirt:
  - {x: 3.0, y: 2.0}               # radius defaults to 0.05 m
  - {x: 7.5, y: 4.0, radius: 0.1}
  - {x: 8.0, y: 1.5}
markers:
  - {label: marker/1, x: 9.9, y: 3.0, z: 0.5, yaw: 3.1416}
wagon: {x: 0.6, y: 5.0, yaw: 0.0, tools: [vacuum, mop]}
blocked:
  - {at_s: 300, until_s: 900, min: [4.0, 2.5], max: [5.0, 3.5]}
failures:
  navigation: 0.05                 # per goal
  tool_change: 0.0
  cleaning: 0.1
  detection_miss: 0.1              # per object in view, per camera frame
robot:                             # every field optional; defaults shown in the README
  radius_m: 0.25
  cleaning_tool: vacuum
  camera: {range_m: 3.0, fov_deg: 90}
