# Parameters of the search-agent node, with their defaults.
# Mirrors msl_agents.search_agent.config.SearchAgentConfig (a unit test checks it).
# Use: search-agent --ros-args -r __ns:=/agent_0 --params-file search_agent.yaml
# ("/**" matches the node in any namespace.) Lengths m, speeds m/s, angles rad, times s.
# strategy: enn | lawnmower | random_walk | brw | gradient | pso | gso | frontier
# (pso and gso are team-coupled: one process, robots:=[agent_0, ...]).
# escape: enn's stall reflex (msl_agents.search.escape); false = the bare networks.
# homing: enn's climbing reflex (msl_agents.search.gradient.Climber); false = the bare networks.
# detector: peakfit (detector_* thresholds = msl_agents.search.detector.DetectorConfig)
#   | peak (peak_* thresholds).
/**:
  ros__parameters:
    robots:
    - ''
    strategy: enn
    policy: ''
    escape: true
    homing: true
    team_size: 0
    team_index: -1
    thrust1: 0.5
    turn_step: 0.1
    dt: 0.1
    radius: 0.2
    confirm_radius: 1.0
    seed: 0
    report_id_base: 0
    sensor_qos: best_effort
    max_pending: 64
    wait_searchers: 0
    wait_deciders: 0
    match_timeout: 15.0
    detector: peakfit
    peak_threshold: 0.4
    peak_drop: 0.1
    peak_separation: 2.0
    detector_history: 15
    detector_min_peak: 0.05
    detector_min_snr: 8.0
    detector_min_curvature: 0.015625
    detector_max_offset: 1.2
    detector_max_gap: 0.6
    detector_max_overshoot: 1.25
    detector_curvature_t: 3.0
    detector_wall_clearance: 0.25
    detector_max_position_se: 0.3
    detector_max_residual: 0.2
    detector_min_samples: 12
    detector_confirm_ticks: 3
    detector_agree_radius: 0.4
    detector_exclusion_radius: 2.0
    detector_max_reports: 32
    detector_fit_every: 2
    detector_near_top: 0.92
