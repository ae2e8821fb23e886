# expect: 7:14 cannot read included file
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    include: no-such-file.yaml
    transitions: {succeeded: succeeded, failed: failed}
