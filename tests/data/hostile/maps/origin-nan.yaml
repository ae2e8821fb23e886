image: tiny.pgm
resolution: 0.05
origin: [0, .nan, 0]
