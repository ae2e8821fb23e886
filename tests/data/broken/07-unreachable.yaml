# expect: 9:3 unreachable
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
  LONELY:
    behavior: AnalyzeMap
    transitions: {succeeded: A, aborted: failed}
