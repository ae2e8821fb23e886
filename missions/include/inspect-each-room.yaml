# The room loop shared by clean-building.yaml and inspect-rooms.yaml: go into the next room,
# switch detection on, inspect, switch detection off; rooms that cannot be reached are marked
# unreachable by GoToNextUnprocessedRoom. Needs `room_plan` and `rooms` (from AnalyzeMap).
version: 1
name: INSPECT_EACH_ROOM
outcomes: [succeeded, failed]
initial: NEXT_ROOM
states:
  NEXT_ROOM:
    behavior: GoToNextUnprocessedRoom
    params: {random_attempts: 5}
    transitions: {succeeded: DETECTION_ON, no_rooms_left: succeeded, aborted: failed}
  DETECTION_ON:
    behavior: DetectionOn
    transitions: {succeeded: INSPECT, aborted: failed}
  INSPECT:
    behavior: InspectRoom
    params: {step_m: 1.5, clearance_m: 0.4}
    transitions: {succeeded: DETECTION_OFF, aborted: DETECTION_OFF}
  DETECTION_OFF:
    behavior: DetectionOff
    transitions: {succeeded: NEXT_ROOM, aborted: failed}
