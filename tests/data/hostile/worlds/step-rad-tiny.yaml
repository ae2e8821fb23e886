robot:
  step_rad: 1e-12
