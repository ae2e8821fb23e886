version: 1
map: ../maps/three-rooms.yaml      # the robots' map (relative to this file): segmented here once
mission: inspect-rooms.yaml        # a file of each robot's `serve --missions` folder, sent by name
missions: ../../../missions        # that folder's copy here: the mission is checked before anything moves
# method: voronoi                  # segmentation method: the one the mission's AnalyzeMap uses
# speed_mps: 0.5                   # driving speed assumed for the allocation
# work_s_per_m2: 1.0               # inspection time per m² of room floor assumed for the allocation
robots:
  - {name: r1, start: [0.5, 2.0], parameters: {seed: 1}}   # namespace /r1 (the name) unless
  - {name: r2, start: [3.5, 2.0], parameters: {seed: 2}}   #   `namespace: /fleet/r2` is given;
  - {name: r3, parameters: {seed: 3}}                      #   without `start`: its amcl_pose
