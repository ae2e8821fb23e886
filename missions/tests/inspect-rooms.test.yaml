# Tests of missions/inspect-rooms.yaml against the scripted mock (`roomtour test`).
version: 1
mission: ../inspect-rooms.yaml
scenario: scenarios/three-rooms.yaml
cases:
  - name: everything works
    expect:
      outcome: succeeded
      entered: [ANALYZE_MAP, ROOMS/NEXT_ROOM, ROOMS/INSPECT, RETURN]
      report: {room_count: 3, other_rooms: inspected, dirt: [unreached, unreached]}
      max_sim_time_s: 300

  - name: the map cannot be read
    scenario: {extends: scenarios/three-rooms.yaml, map_fails: map server down}
    expect: {outcome: failed, not_entered: [ROOMS, RETURN]}

  - name: the navigation server goes away while entering a room
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: room_entry, reply: fail, error: server_lost}]
    expect: {outcome: failed, not_entered: [ROOMS/INSPECT, RETURN], report: {other_rooms: not_attempted}}

  - name: the right room cannot be entered
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: room_entry, room: 3, reply: fail}]
    expect: {outcome: succeeded, report: {rooms: {3: unreachable}, other_rooms: inspected}}

  - name: detection cannot be switched on
    scenario: {extends: scenarios/three-rooms.yaml, detector: [{switch: on}]}
    expect: {outcome: failed, not_entered: [ROOMS/INSPECT]}

  - name: detection cannot be switched off
    scenario: {extends: scenarios/three-rooms.yaml, detector: [{switch: off}]}
    expect: {outcome: failed, entered: [ROOMS/DETECTION_OFF], not_entered: [RETURN]}

  - name: the navigation server goes away once during an inspection
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, reply: fail, error: server_lost, times: 1}]
    expect: {outcome: succeeded, report: {other_rooms: inspected}}

  - name: the return fails
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: return, reply: fail, error: blocked}]
    expect: {outcome: failed, entered: [RETURN], report: {other_rooms: inspected}}

  - name: a goal that hangs is preempted at a time
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, room: 2, reply: hang}]
      interventions: [{do: preempt, at_s: 500}]
    expect:
      outcome: preempted
      not_entered: [RETURN]
      report: {rooms: {2: incomplete}}

  - name: a soft cancel makes one goal fail and the mission goes on
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, call: 3, reply: hang}]
      interventions: [{do: soft_cancel, at_s: 200}]
    expect:
      outcome: succeeded
      report: {other_rooms: inspected}

  - name: detections injected in the robot's frame and at a time
    scenario:
      extends: scenarios/three-rooms.yaml
      dirt: []
      # The first inspection goal takes a minute: detection is on at 30 s.
      navigate: [{purpose: inspection, times: 1, after_s: 60}]
      detections:
        - {label: dirt, frame: robot, pose: [0.4, 0.0], near: [0.5, 2.0], within_m: 2.0}
        - {label: dirt, pose: [4.0, 3.0], at_s: 30}
    expect: {outcome: succeeded, report: {dirt: [unreached, unreached]}}
