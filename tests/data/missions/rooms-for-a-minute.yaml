# Inspect rooms for 60 seconds of robot time, then stop: the timeout test of tests/e2e.
version: 1
name: ROOMS_FOR_A_MINUTE
outcomes: [succeeded, failed, late]
initial: ANALYZE_MAP
states:
  ANALYZE_MAP:
    behavior: AnalyzeMap
    transitions: {succeeded: ROOMS, aborted: failed}
  ROOMS:
    timeout:
      seconds: 60
      body: {include: include/inspect-each-room.yaml}
    transitions: {succeeded: succeeded, failed: failed, timed_out: late}
