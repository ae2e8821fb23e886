image: tiny.pgm
resolution: 1e-9
origin: [0, 0, 0]
