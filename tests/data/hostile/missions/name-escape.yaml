version: 1
name: "ROOMS\e[2J\e[31m"
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
