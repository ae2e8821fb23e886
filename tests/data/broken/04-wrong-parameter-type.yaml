# expect: 8:27 expected u32
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    params: {exact_limit: lots}
    transitions: {succeeded: succeeded, aborted: failed}
