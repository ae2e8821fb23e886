image: missing.pgm
resolution: 0.05
