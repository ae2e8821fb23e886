version: 1
name: M
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: DetectionOn
    params: {dirt_merge_m: 1e300}
    transitions: {succeeded: succeeded, aborted: failed}
