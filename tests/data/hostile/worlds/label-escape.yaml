markers:
  - {label: "m\e[2J", x: 1.0, y: 1.0}
