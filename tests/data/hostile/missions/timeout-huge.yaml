version: 1
name: T
outcomes: [succeeded, failed]
initial: A
states:
  A:
    timeout: {seconds: 1e300, body: {behavior: AnalyzeMap}}
    transitions: {succeeded: succeeded, aborted: failed}
