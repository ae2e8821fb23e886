# The smallest useful mission: plan the rooms, go into the first one and inspect it.
#   cargo run --release -- run missions/examples/first-room.yaml
version: 1
name: FIRST_ROOM
outcomes: [succeeded, failed]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: GO, aborted: failed}
  GO:
    behavior: GoToNextUnprocessedRoom
    transitions: {succeeded: INSPECT, no_rooms_left: succeeded, aborted: failed}
  INSPECT:
    behavior: InspectRoom
    params: {step_m: 1.0}
    transitions: {succeeded: succeeded, aborted: failed}
