# Three rooms in a row (9 m x 5 m at 0.1 m), for the shipped mission tests (missions/tests/*.test.yaml)
image: three-rooms.pgm
resolution: 0.1
origin: [-1.0, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
