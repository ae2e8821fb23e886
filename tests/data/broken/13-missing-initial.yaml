# expect: 4:10 initial state `STRAT`
version: 1
outcomes: [succeeded, failed]
initial: STRAT
states:
  START:
    behavior: AnalyzeMap
    transitions: {succeeded: succeeded, aborted: failed}
