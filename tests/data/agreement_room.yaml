# A small world for the runner-vs-ROS agreement test (tests/test_benchmark_agreement.py):
# 20 x 12 m with one interior wall, two well separated sources, two search agents and
# the MDP agent, a 0.2 s tick (as the generated families) and a short mission.
# A long lockstep timeout: a tick is never closed before every robot answered.
name: agreement_room
seed: 11
world:
  resolution: 1.0
  map: |
    ####################
    #..................#
    #..................#
    #..................#
    #.........#........#
    #.........#........#
    #.........#........#
    #.........#........#
    #..................#
    #..................#
    #..................#
    ####################
sources:
  - {x: 4.5, y: 8.5, intensity: 1.0, profile: gaussian, spread: 2.5}
  - {x: 15.5, y: 3.5, intensity: 0.8, profile: gaussian, spread: 2.5}
beacons: {model: range, noise_std: 0.2}
robots:
  search_agents: 2
  mdp_agent: true
  start: [8.5, 5.5, 0.0]
  turn_step: 0.2
mission:
  dt: 0.2
  max_time: 200.0
  lockstep_timeout: 30.0   # wall s: a loaded machine must not drop a tick (the runs must agree)
