robto:
  radius_m: 0.3
