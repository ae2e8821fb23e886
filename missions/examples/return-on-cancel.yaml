# Soft cancel routed to the return: inspect every room, and when the active state is
# cancelled (Ctrl-C once, or the viewer's "Cancel state" button) drive back to the start.
# A second Ctrl-C (or "Stop (preempt)") stops everything, the return too.
#   cargo run --release -- run missions/examples/return-on-cancel.yaml --speed 5
version: 1
name: RETURN_ON_CANCEL
description: Inspect every room; on a soft cancel, return to the start and end `cancelled`.
journal: [dirt, markers, rooms]
outcomes: [succeeded, failed, cancelled]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: ROOMS, aborted: failed}
  ROOMS:
    # A cancelled state inside the room loop ends the loop `preempted` (it has no
    # `preempted` transition of its own); this one takes it to the return.
    include: include/inspect-each-room.yaml
    transitions: {succeeded: RETURN, failed: failed, preempted: RETURN_CANCELLED}
  RETURN:
    behavior: GoToStart
    transitions: {succeeded: succeeded, aborted: failed}
  RETURN_CANCELLED:
    behavior: GoToStart
    transitions: {succeeded: cancelled, aborted: failed}
