# expect: 8:58 has no outcome `failed`
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed, failed: failed}
