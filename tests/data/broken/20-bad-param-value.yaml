# expect: 8:22 `step_m`
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: InspectRoom
    params: {step_m: -1.0}
    transitions: {succeeded: succeeded, aborted: failed}
