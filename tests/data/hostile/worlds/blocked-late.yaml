blocked:
  - {at_s: 1e300, min: [0, 0], max: [1, 1]}
