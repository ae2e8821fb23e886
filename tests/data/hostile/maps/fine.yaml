image: tiny.pgm
resolution: 0.01
origin: [0, 0, 0]
