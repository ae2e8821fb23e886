robot:
  camera:
    range_m: 20
