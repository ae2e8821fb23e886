# Inspect every room, then clean each spot once without verifying it (a nested machine and
# a remapped key: the inner machine calls the spot it works on `spot`).
#   cargo run --release -- run missions/examples/clean-found-dirt.yaml --dirt 10
version: 1
name: CLEAN_FOUND_DIRT
outcomes: [succeeded, failed]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: ROOMS, aborted: failed}
  ROOMS:
    include: include/inspect-each-room.yaml
    transitions: {succeeded: TOOL, failed: failed}
  TOOL:
    behavior: ChangeTool
    params: {tool: vacuum, wagon_marker: marker/wagon}
    transitions: {succeeded: SPOTS, aborted: failed}
  SPOTS:
    machine:
      outcomes: [done]
      initial: NEXT
      states:
        NEXT:
          behavior: GoToNextUnprocessedDirt
          remap: {current_dirt: spot}
          transitions: {succeeded: CLEAN, no_dirt_left: done, aborted: NEXT}
        CLEAN:
          behavior: Clean
          remap: {current_dirt: spot}
          transitions: {succeeded: NEXT, aborted: NEXT}
    transitions: {done: succeeded}
