# A 31 x 21 maze (a depth-first maze with a few extra openings so that it has
# loops) with three geodesic sources of decreasing intensity in dead ends:
# once the strongest is confirmed and attenuated (§7.3), the weaker ones
# become perceivable.
name: maze_three
seed: 333
world:
  resolution: 1.0
  map: |
    ###############################
    #.....#.......................#
    #####.#.#########.#####.###.#.#
    #...#.#.#.......#...#.#.....#.#
    #.#.#.#.#.#####.###.#.#.#######
    #.#...#.#.....#...#...#.#.....#
    #.#######.###.###.#####.#.###.#
    #.#.....#.#.......#...#.....#.#
    #.###.#.###.#.#.###.#.###.#.#.#
    #...........#.#.#...#.....#...#
    #############.#.#.#####.#.#.#.#
    #.#.........#...#.#...#.#.#.#.#
    #.#.#.#.#.#.#.###.###.#.###.#.#
    #...#...#...#.#.#...#.#.#...#.#
    #.#.#####.#.#.#.#.#.#.#.#.###.#
    #.....#...#...#...#.#.#.#.#.#.#
    ###.#.#.#####.#####.#.#.#.#.#.#
    #...#.#.#.....#...#...#...#.#.#
    #.###.#.#.#####.#.#.#.#####.#.#
    #.....#.........#...#.........#
    ###############################
sources:
  - {x: 1.5, y: 19.5, intensity: 1.0, profile: geodesic, spread: 6.0}    # north-west dead end
  - {x: 29.5, y: 1.5, intensity: 0.6, profile: geodesic, spread: 6.0}    # south-east corner
  - {x: 1.5, y: 9.5, intensity: 0.3, profile: geodesic, spread: 6.0}     # west dead end
beacons:
  model: range
  noise_std: 0.2
  outlier_prob: 0.05           # reverberation between maze walls
robots:
  search_agents: 2
  mdp_agent: true              # start defaults to the map centre (15.5, 10.5), a free cell
mission:
  dt: 0.1
  max_time: 600.0
