version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    include: ../../../../../../etc/hostname
    transitions: {succeeded: succeeded, failed: failed}
