version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    include: secret.yaml
    transitions: {succeeded: succeeded, failed: failed}
