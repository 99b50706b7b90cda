# The default mission: small and fast, run by the README's main command.
# A 20 x 12 m basin with two interior walls, two sources (one gaussian, one
# geodesic whose plume bends around the lower wall), two search agents and the
# MDP agent deployed at the centre (§7.2), range beacons at the four corners
# (§6.4) and no current. Finishes within two simulated minutes.
name: default_mission
seed: 1
world:
  resolution: 1.0               # m per cell
  map: |                        # first line = northern-most row; '#' obstacle, '.' free
    ####################
    #..................#
    #..................#
    #....#######.......#
    #..........#.......#
    #..........#.......#
    #..................#
    #..................#
    #.......#######....#
    #..................#
    #..................#
    ####################
sources:
  - {x: 16.5, y: 9.5, intensity: 1.0, profile: gaussian, spread: 2.5}
  - {x: 4.5, y: 2.5, intensity: 0.7, profile: geodesic, spread: 3.0}
beacons:
  model: range                  # positions default to the four map corners
  noise_std: 0.2                # m
  outlier_prob: 0.02            # reverberation outliers
current:
  direction_deg: 0
  tide: none
robots:
  search_agents: 2
  mdp_agent: true
  start: [10.5, 6.5, 0.0]       # x, y (m), yaw (rad); robots are spread on free cells around it
sensors:
  ray_angles_deg: [-90, -45, 0, 45, 90]
  ray_length: 1.5
  noise_std: 0.01
mission:
  dt: 0.1
  max_time: 120.0
  confirm_radius: 1.0
  attenuation: 0.1
  coverage_goal: 0.95
