# A Fig. 5.15-style world (§5.4.2): gradient sources modelled by the distance
# around obstacles (dynamic programming / shortest paths on the grid), so the
# signal does not leak through walls. 24 x 16 m, several wall segments, two
# geodesic sources on either side of the long central wall: near the wall the
# Euclidean distance to the other side is short but the geodesic one is long.
name: fig515_geodesic
seed: 515
world:
  resolution: 1.0
  map: |
    ########################
    #.........#............#
    #.........#............#
    #.........#....#####...#
    #...####..#....#.......#
    #......#..#....#.......#
    #......#.......#.......#
    #......#.......#.......#
    #......#####...#.......#
    #..............#...#####
    #..............#.......#
    #####..........#.......#
    #...#..........#.......#
    #...#......#####.......#
    #..........#...........#
    ########################
sources:
  - {x: 3.5, y: 12.5, intensity: 1.0, profile: geodesic, spread: 4.0}    # north-west room
  - {x: 19.5, y: 8.5, intensity: 0.8, profile: geodesic, spread: 4.0}    # east, behind the wall
beacons:
  model: range
  noise_std: 0.2
current:
  tide: none
robots:
  search_agents: 2
  mdp_agent: true
  start: [12.5, 8.5, 0.0]
mission:
  dt: 0.1
  max_time: 300.0
