# Small world for topic-level tests: two rooms joined by a door, two sources.
name: two_rooms
seed: 7
world:
  resolution: 1.0
  map: |
    ##########
    #....#...#
    #........#
    ##########
sources:
  - {x: 7.5, y: 2.5, intensity: 1.0, profile: gaussian, spread: 3.0}
  - {x: 2.5, y: 1.5, intensity: 0.6, profile: geodesic, spread: 4.0}
robots:
  search_agents: 2
  mdp_agent: true
  start: [4.5, 1.5, 0.0]
mission:
  dt: 0.1
  max_time: 30.0
