image: tiny.pgm
resolution: 0.05
origin: [1e300, 0, 0]
