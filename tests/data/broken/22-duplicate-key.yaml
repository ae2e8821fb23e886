# expect: 7:3 invalid YAML
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A: {behavior: AnalyzeMap, transitions: {succeeded: succeeded, aborted: failed}}
  A: {behavior: AnalyzeMap, transitions: {succeeded: succeeded, aborted: failed}}
