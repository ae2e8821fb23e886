version: 1
name: S
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: InspectRoom
    params: {step_m: 1e-9}
    transitions: {succeeded: succeeded, aborted: failed}
