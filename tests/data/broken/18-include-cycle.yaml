# expect: 7:14 include cycle
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    include: 18-include-cycle.yaml
    transitions: {succeeded: succeeded, failed: failed}
