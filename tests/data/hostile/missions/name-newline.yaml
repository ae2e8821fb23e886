version: 1
name: "two\nlines"
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
