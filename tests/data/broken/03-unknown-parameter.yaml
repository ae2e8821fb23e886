# expect: 8:30 has no parameter `methd`
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    params: {exact_limit: 5, methd: morphological}
    transitions: {succeeded: succeeded, aborted: failed}
