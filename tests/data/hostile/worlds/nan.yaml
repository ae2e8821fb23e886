dirt:
  - {x: .nan, y: 1.0}
