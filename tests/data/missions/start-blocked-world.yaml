# The default building's world with the start blocked after 60 simulated seconds: the return
# leg of a mission must fail (tests/e2e).
seed: 7
start: {x: 20.5, y: 11.5, yaw: 0}
wagon: {x: 0.8, y: 6.75, yaw: 0, tools: [vacuum, mop]}
robot:
  initial_tool: mop
  cleaning_tool: vacuum
dirt:
  - {x: 3.2, y: 19.5}
  - {x: 9, y: 18.6}
  - {x: 11.5, y: 20}
  - {x: 16, y: 21.8}
  - {x: 23.5, y: 20}
  - {x: 30.5, y: 19}
  - {x: 37, y: 21.5}
  - {x: 5, y: 15.8}
  - {x: 26, y: 15.5}
  - {x: 38, y: 15.7}
  - {x: 4.5, y: 12.5}
  - {x: 9.5, y: 12}
  - {x: 14.5, y: 9.5}
  - {x: 20.5, y: 9}
  - {x: 28, y: 11.5}
  - {x: 34, y: 9.5}
  - {x: 38.5, y: 13.5}
  - {x: 12, y: 6.8}
  - {x: 30, y: 6.5}
  - {x: 5.5, y: 4}
  - {x: 12, y: 4.5}
  - {x: 19.5, y: 3.5}
  - {x: 28.5, y: 4}
  - {x: 34, y: 4}
  - {x: 37.5, y: 3.6}
markers:
  - {label: marker/wagon, x: 0.8, y: 6.75, yaw: 0.0000}
  - {label: marker/1, x: 17, y: 14.35, yaw: -1.5708}
  - {label: marker/2, x: 23.5, y: 17.15, yaw: 1.5708}
  - {label: marker/3, x: 39.85, y: 11, yaw: 3.1416}
  - {label: marker/4, x: 16, y: 0.15, yaw: 1.5708}
blocked:
  - {at_s: 60, min: [19.7, 10.7], max: [21.3, 12.3]}
