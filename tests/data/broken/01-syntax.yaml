# expect: 4:8 invalid YAML
version: 1
outcomes: [succeeded
initial: A
states: {}
