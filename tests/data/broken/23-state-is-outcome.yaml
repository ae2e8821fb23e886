# expect: 9:3 both a state and an outcome
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: failed, aborted: failed}
  failed:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: succeeded}
