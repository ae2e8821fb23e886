# Three fake Nav2 robots on the three-room map (tests/ros2/run.sh's fleet test), each running
# `roomtour serve --missions missions` from the repository's root.
version: 1
map: ../maps/three-rooms.yaml
mission: inspect-rooms.yaml
missions: ../../../missions
robots:
  - {name: r1, start: [0.5, 2.0], parameters: {seed: 1}}
  - {name: r2, start: [3.5, 2.0], parameters: {seed: 2}}
  - {name: r3, start: [6.5, 2.0], parameters: {seed: 3}}
