# Three rooms in a row (9 m x 5 m; doors at y 1.5-2.5 m), the robot in the left room, the tool
# wagon (vacuum, mop) by its top wall, one dirt spot in the middle room and one in the right
# room. Every action succeeds at once unless a test scripts it otherwise.
version: 1
description: three rooms, a wagon, two dirt spots
map: {file: ../maps/three-rooms.yaml}
start: [0.5, 1.0, 0.0]
wagon: {x: 1.0, y: 3.8, tools: [vacuum, mop]}
markers:
  - {label: marker/door, x: 2.1, y: 2.0}
dirt:
  - {x: 4.0, y: 1.0}
  - {x: 6.5, y: 3.0}
speed_m_s: 0.5
tool_change_s: 20
clean_s: 10
