# The 30 x 20 grid world with walls of §6.3 (Fig. 6.1) used for the particle
# filter experiments of §6.4: four acoustic beacons at the corners of the grid
# world (range model, Gaussian noise, some reverberation outliers and missed
# pings), rooms joined by gaps, three sources.
name: walls_30x20
seed: 63
world:
  resolution: 1.0
  map: |
    ##############################
    #............#...............#
    #............#...............#
    #............#.......#########
    #............#...............#
    #....#########...............#
    #............................#
    #............................#
    #.........#.......#..........#
    #.........#.......#..........#
    #.........#.......#..........#
    #.........#.......#..........#
    #.........#########..........#
    #............................#
    #............................#
    #######.........#............#
    #...............#............#
    #...............#............#
    #...............#............#
    ##############################
sources:
  - {x: 3.5, y: 16.5, intensity: 1.0, profile: gaussian, spread: 2.5}
  - {x: 25.5, y: 3.5, intensity: 0.8, profile: exponential, spread: 2.0}
  - {x: 14.5, y: 10.5, intensity: 0.5, profile: geodesic, spread: 3.0}   # inside the U-shaped room
beacons:
  positions: [[0, 0], [30, 0], [30, 20], [0, 20]]   # the four corners (§6.4)
  model: range
  noise_std: 0.2
  outlier_prob: 0.05
  miss_prob: 0.02
robots:
  search_agents: 2
  mdp_agent: true
  start: [15.5, 14.5, -1.5708]   # in the corridor north of the U-shaped room, facing south
mission:
  dt: 0.1
  max_time: 400.0
