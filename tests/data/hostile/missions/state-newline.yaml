version: 1
outcomes: [succeeded, failed]
initial: A
states:
  "A\nB":
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
