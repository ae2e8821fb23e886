robot:
  step_m: 1e-9
