version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    include: /etc/passwd
    transitions: {succeeded: succeeded, failed: failed}
