# The live viewer test's mission (tests/viewer/run.sh): inspect the rooms, and after a soft
# cancel ("Cancel state") go on with the room loop again, so that the mission is still
# running for the hard stop ("Stop (preempt)").
version: 1
name: INSPECT_OR_GO_ON
journal: [dirt, markers, rooms]
outcomes: [succeeded, failed, cancelled]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: ROOMS, aborted: failed}
  ROOMS:
    include: include/inspect-each-room.yaml
    transitions: {succeeded: RETURN, failed: failed, preempted: AFTER_CANCEL}
  AFTER_CANCEL:
    include: include/inspect-each-room.yaml
    transitions: {succeeded: RETURN, failed: failed}
  RETURN:
    behavior: GoToStart
    transitions: {succeeded: succeeded, aborted: failed}
