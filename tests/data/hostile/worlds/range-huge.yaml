robot:
  camera:
    range_m: 1e9
