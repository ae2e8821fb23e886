# Tests of missions/clean-building.yaml against the scripted mock (`roomtour test`).
# Rooms of the three-room map: 1 left (the start), 2 middle, 3 right.
version: 1
mission: ../clean-building.yaml
scenario: scenarios/three-rooms.yaml
cases:
  - name: everything works
    expect:
      outcome: succeeded
      entered: [ANALYZE_MAP, INSPECT_ROOMS/INSPECT, CHANGE_TOOL, CLEAN_DIRT/CLEAN, CLEAN_DIRT/VERIFY, RETURN]
      userdata: {tool: vacuum}
      report: {room_count: 3, other_rooms: inspected, dirt: [cleaned, cleaned]}
      max_sim_time_s: 600

  - name: the map cannot be read
    scenario: {extends: scenarios/three-rooms.yaml, map_fails: map server down}
    expect:
      outcome: failed
      outcome_reason: map server down
      not_entered: [INSPECT_ROOMS]

  - name: the tool change fails
    description: the wagon is reached but the change fails; nothing is cleaned
    scenario:
      extends: scenarios/three-rooms.yaml
      change_tool: [{reply: fail, reason: gripper jammed}]
    expect:
      outcome: failed
      outcome_reason: gripper jammed
      entered: [INSPECT_ROOMS, CHANGE_TOOL]
      not_entered: [CLEAN_DIRT, RETURN]
      report: {other_rooms: inspected, dirt: [unreached, unreached]}

  - name: the wagon lacks the tool
    scenario:
      extends: scenarios/three-rooms.yaml
      wagon: {x: 1.0, y: 3.8, tools: [mop]}
    expect:
      outcome: failed
      not_entered: [CLEAN_DIRT]

  - name: every goal in the middle room fails
    description: room 2 is marked unreachable and skipped; its dirt is never seen
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{room: 2, reply: fail, error: unreachable}]
    expect:
      outcome: succeeded
      report: {rooms: {2: unreachable}, other_rooms: inspected, dirt: [cleaned]}

  - name: preempt during cleaning
    scenario:
      extends: scenarios/three-rooms.yaml
      interventions: [{do: preempt, on_enter: CLEAN_DIRT/CLEAN, after_s: 2}]
    expect:
      outcome: preempted
      outcome_reason: CLEAN
      entered: [CHANGE_TOOL, CLEAN_DIRT/CLEAN]
      not_entered: [CLEAN_DIRT/VERIFY, RETURN]
      userdata: {tool: vacuum}
      report: {other_rooms: inspected, dirt: [unreached, unreached]}

  - name: a dirt detection injected in the right room
    description: no dirt in the world, one detection when the robot stops near (6, 2); it is cleaned and verified
    scenario:
      extends: scenarios/three-rooms.yaml
      dirt: []
      detections: [{label: dirt, pose: [6.0, 1.0], near: [6.0, 2.0], within_m: 3.0}]
    expect:
      outcome: succeeded
      entered: [CLEAN_DIRT/CLEAN, CLEAN_DIRT/VERIFY]
      report: {dirt: [cleaned]}

  - name: the navigation server goes away while entering a room
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: room_entry, reply: fail, error: server_lost}]
    expect:
      outcome: failed
      not_entered: [INSPECT_ROOMS/INSPECT, CHANGE_TOOL]
      report: {other_rooms: not_attempted}

  - name: detection cannot be switched on
    scenario:
      extends: scenarios/three-rooms.yaml
      detector: [{switch: on, reason: camera unplugged}]
    expect:
      outcome: failed
      not_entered: [INSPECT_ROOMS/INSPECT]

  - name: detection cannot be switched off
    scenario:
      extends: scenarios/three-rooms.yaml
      detector: [{switch: off}]
    expect:
      outcome: failed
      entered: [INSPECT_ROOMS/INSPECT, INSPECT_ROOMS/DETECTION_OFF]
      not_entered: [CHANGE_TOOL]

  - name: the navigation server goes away once during an inspection
    description: that inspection aborts and detection goes off; the room is entered and inspected again
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: inspection, reply: fail, error: server_lost, times: 1}]
    expect:
      outcome: succeeded
      entered: [INSPECT_ROOMS/INSPECT, INSPECT_ROOMS/DETECTION_OFF, INSPECT_ROOMS/NEXT_ROOM, INSPECT_ROOMS/INSPECT]
      report: {other_rooms: inspected}

  - name: the first clean fails, the second works
    scenario:
      extends: scenarios/three-rooms.yaml
      clean: [{call: 1, reply: fail, reason: brush stuck}]
    expect:
      outcome: succeeded
      entered: [CLEAN_DIRT/CLEAN, CLEAN_DIRT/VERIFY, CLEAN_DIRT/CLEAN, CLEAN_DIRT/VERIFY]
      report: {dirt: [cleaned, cleaned]}

  - name: the navigation server goes away on the way to dirt
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: dirt_approach, reply: fail, error: server_lost}]
    expect:
      outcome: failed
      not_entered: [CLEAN_DIRT/CLEAN, RETURN]

  - name: the navigation server goes away while verifying
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: verify, reply: fail, error: server_lost}]
    expect:
      outcome: failed
      not_entered: [RETURN]

  - name: the return fails
    scenario:
      extends: scenarios/three-rooms.yaml
      navigate: [{purpose: return, reply: fail, reason: door closed}]
    expect:
      outcome: failed
      outcome_reason: door closed
      entered: [CLEAN_DIRT, RETURN]
      report: {dirt: [cleaned, cleaned]}
