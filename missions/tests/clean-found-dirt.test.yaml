# Tests of missions/examples/clean-found-dirt.yaml (spots cleaned once, not verified).
version: 1
mission: ../examples/clean-found-dirt.yaml
scenario: scenarios/three-rooms.yaml
cases:
  - name: everything works
    expect:
      outcome: succeeded
      entered: [ROOMS/INSPECT, TOOL, SPOTS/NEXT, SPOTS/CLEAN]
      userdata: {tool: vacuum}
      report: {other_rooms: inspected, dirt: [cleaned, cleaned]}

  - name: the map cannot be read
    scenario: {extends: scenarios/three-rooms.yaml, map_fails: no map}
    expect: {outcome: failed, not_entered: [ROOMS]}

  - name: the navigation server goes away while entering a room
    scenario: {extends: scenarios/three-rooms.yaml, navigate: [{purpose: room_entry, reply: fail, error: server_lost}]}
    expect: {outcome: failed, not_entered: [TOOL]}

  - name: detection cannot be switched on
    scenario: {extends: scenarios/three-rooms.yaml, detector: [{switch: on}]}
    expect: {outcome: failed, not_entered: [ROOMS/INSPECT]}

  - name: detection cannot be switched off
    scenario: {extends: scenarios/three-rooms.yaml, detector: [{switch: off}]}
    expect: {outcome: failed, not_entered: [TOOL]}

  - name: an inspection aborts once
    scenario: {extends: scenarios/three-rooms.yaml, navigate: [{purpose: inspection, reply: fail, error: server_lost, times: 1}]}
    expect: {outcome: succeeded, report: {other_rooms: inspected}}

  - name: the tool change fails
    scenario: {extends: scenarios/three-rooms.yaml, change_tool: [{reply: fail}]}
    expect: {outcome: failed, not_entered: [SPOTS], report: {dirt: [unreached, unreached]}}

  - name: the navigation server goes away once on the way to dirt
    description: NEXT aborts and is tried again; both spots are cleaned
    scenario: {extends: scenarios/three-rooms.yaml, navigate: [{purpose: dirt_approach, reply: fail, error: server_lost, times: 1}]}
    expect: {outcome: succeeded, report: {dirt: [cleaned, cleaned]}}

  - name: cleaning fails in the middle room
    scenario: {extends: scenarios/three-rooms.yaml, clean: [{room: 2, reply: fail}]}
    expect: {outcome: succeeded, report: {dirt: [cleaned, failed]}}
