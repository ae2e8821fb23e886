# expect: 7:15 unknown behaviour `AnalyseMap`
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyseMap
    transitions: {succeeded: succeeded, aborted: failed}
