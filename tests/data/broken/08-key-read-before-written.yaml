# expect: 6:3 before any state writes it
version: 1
outcomes: [succeeded, failed]
initial: CLEAN
states:
  CLEAN:
    behavior: Clean
    transitions: {succeeded: succeeded, aborted: failed}
