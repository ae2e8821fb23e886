# expect: 8:50 `INSPCT`
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: INSPCT}
