# The AutoPnP cleaning scenario: inspect every room for dirt, then clean every spot found.
#
#   cargo run --release -- run missions/clean-building.yaml
#
# Analyse the map; for each room go there, switch detection on, inspect, switch detection off;
# then fetch the cleaning tool; for each dirt spot go there, clean, look at it again from an
# inspection location and verify; finally return to the start pose (a failed return fails the
# mission).
version: 1
name: CLEAN_BUILDING
description: Inspect every room of the building for dirt, then clean and verify every spot.

# Synced to the journal after every state that changes them (`--journal DIR`, `--resume`), in
# this order: a room is journaled as done only after the dirt and markers seen in it.
journal: [dirt, markers, rooms]

outcomes: [succeeded, failed]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: INSPECT_ROOMS, aborted: failed}

  INSPECT_ROOMS:
    include: include/inspect-each-room.yaml
    transitions: {succeeded: CHANGE_TOOL, failed: failed}

  CHANGE_TOOL:
    behavior: ChangeTool
    params: {tool: vacuum, wagon_marker: marker/wagon}
    transitions: {succeeded: CLEAN_DIRT, aborted: failed}

  CLEAN_DIRT:
    machine:
      outcomes: [done, failed]
      initial: GO_TO_DIRT
      states:
        GO_TO_DIRT:
          behavior: GoToNextUnprocessedDirt
          transitions: {succeeded: CLEAN, no_dirt_left: done, aborted: failed}
        CLEAN:
          behavior: Clean
          transitions: {succeeded: VERIFY, aborted: VERIFY}
        VERIFY:
          behavior: GoToInspectLocation
          transitions: {cleaned: GO_TO_DIRT, dirty: GO_TO_DIRT, aborted: failed}
    transitions: {done: RETURN, failed: failed}

  RETURN:
    behavior: GoToStart
    params: {tolerance_m: 0.5, attempts: 3}
    transitions: {succeeded: succeeded, aborted: failed}
