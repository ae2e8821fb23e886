# expect: 7:5 unknown field `transition`
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    transition: {succeeded: succeeded}
    behavior: AnalyzeMap
