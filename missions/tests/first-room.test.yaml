# Tests of missions/examples/first-room.yaml.
version: 1
mission: ../examples/first-room.yaml
scenario: scenarios/three-rooms.yaml
cases:
  - name: the first room is inspected
    expect:
      outcome: succeeded
      entered: [ANALYZE_MAP, GO, INSPECT]
      report: {room_count: 3, room_counts: {inspected: 1, not_attempted: 2}}

  - name: the map cannot be read
    scenario: {extends: scenarios/three-rooms.yaml, map_fails: no map}
    expect: {outcome: failed, not_entered: [GO]}

  - name: no room can be entered
    scenario: {extends: scenarios/three-rooms.yaml, navigate: [{purpose: room_entry, reply: fail}]}
    expect: {outcome: succeeded, not_entered: [INSPECT], report: {other_rooms: unreachable}}

  - name: the navigation server goes away while entering
    scenario: {extends: scenarios/three-rooms.yaml, navigate: [{purpose: room_entry, reply: fail, error: server_lost}]}
    expect: {outcome: failed, not_entered: [INSPECT]}

  - name: the navigation server goes away during the inspection
    scenario: {extends: scenarios/three-rooms.yaml, navigate: [{purpose: inspection, reply: fail, error: server_lost}]}
    expect: {outcome: failed, entered: [INSPECT], report: {room_counts: {incomplete: 1, not_attempted: 2}}}
