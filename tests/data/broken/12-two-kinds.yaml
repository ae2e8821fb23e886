# expect: 8:5 exactly one kind
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    include: other.yaml
    transitions: {succeeded: succeeded, aborted: failed}
