# Tests of missions/examples/timed-rooms.yaml: the concurrence, for_each, timeout and retry.
version: 1
mission: ../examples/timed-rooms.yaml
scenario: scenarios/three-rooms.yaml
cases:
  - name: every room is inspected
    expect:
      outcome: succeeded
      entered: [PREPARE/PLAN, EACH_ROOM, DETECTION_OFF]
      report: {other_rooms: inspected}

  - name: the map cannot be read
    scenario: {extends: scenarios/three-rooms.yaml, map_fails: no map}
    expect: {outcome: failed, not_entered: [EACH_ROOM]}

  - name: an inspection aborts once and is retried
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, room: 2, reply: fail, error: server_lost, times: 1}]
    expect: {outcome: succeeded, report: {other_rooms: inspected}}

  - name: an inspection aborts twice and the room is skipped
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, room: 2, reply: fail, error: server_lost, times: 2}]
    expect: {outcome: succeeded, report: {rooms: {2: incomplete}, other_rooms: inspected}}

  - name: an inspection hangs past its two minutes
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, room: 1, reply: hang}]
    expect:
      outcome: succeeded
      report: {rooms: {1: incomplete}, other_rooms: inspected}

  - name: detection cannot be switched off
    scenario: {extends: scenarios/three-rooms.yaml, detector: [{switch: off}]}
    expect: {outcome: failed, entered: [DETECTION_OFF]}
