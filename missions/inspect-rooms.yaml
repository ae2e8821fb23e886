# Visit every room and look for dirt and markers, without cleaning; then return to the start.
#
#   cargo run --release -- run missions/inspect-rooms.yaml --report inspect.json
version: 1
name: INSPECT_ROOMS
description: Analyse the map, go into every room and inspect it with detection on, then return to the start.
journal: [dirt, markers, rooms]
outcomes: [succeeded, failed]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: ROOMS, aborted: failed}
  ROOMS:
    include: include/inspect-each-room.yaml
    transitions: {succeeded: RETURN, failed: failed}
  RETURN:
    behavior: GoToStart
    transitions: {succeeded: succeeded, aborted: failed}
