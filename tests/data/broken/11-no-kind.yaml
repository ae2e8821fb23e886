# expect: 7:5 does not say what it is
version: 1
outcomes: [succeeded]
initial: A
states:
  A:
    transitions: {succeeded: succeeded}
