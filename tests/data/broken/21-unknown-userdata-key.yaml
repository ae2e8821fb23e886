# expect: 3:12 is not used by any state
version: 1
userdata: {tol: vacuum}
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
