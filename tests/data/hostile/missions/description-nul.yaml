version: 1
description: "a\0b"
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
