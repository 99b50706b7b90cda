# Parameters of the MDP-agent node (mdp-agent), with their defaults.
# Mirrors msl_planner.agent_config.AgentConfig (a unit test checks it).
# Use: mdp-agent --ros-args -r __ns:=/mdp_agent --params-file mdp_agent.yaml
# ("/**" matches the node in any namespace.)
/**:
  ros__parameters:
    robot: ''
    confirm_radius: 1.0
    thrust1: 0.5
    thrust2_factor: 3.0
    use_thrust2: true
    boost_distance: 2.0
    turn_step: 0.1
    dt: 0.1
    heading_gain: 3.0
    turn_in_place: 0.8
    connectivity: 8
    p_intended: 0.8
    living_cost: 1.0
    tol: 1.0e-06
    max_sweeps: 100000
    occupied_threshold: 50
    unknown_is_obstacle: true
    action_selection: policy
    particles_max_age: 1.0
    order: fifo
    verify: true
    verify_turn: 1.6
    verify_approach: 0.4
    verify_memory: 3.0
    verify_min_ratio: 0.5
    verify_snr: 5.0
    verify_settle: 0.6
    verify_max_looks: 4
    verify_search_radius: 3.0
    refine_tolerance: 0.25
    stall_time: 6.0
    stall_progress: 0.5
    max_stalls: 3
    block_ahead: 1.5
    backup_time: 1.0
    current_compensation: true
    current_threshold: 0.4
    current_tau: 10.0
    peers:
    - ''
    peer_radius: 1.5
    robot_radius: 0.2
    robot_block_time: 15.0
    return_home: true
    gradient_wait: 0.25
    sensor_qos: best_effort
    wait_searchers: 0
    match_timeout: 15.0
    resume_file: ''
    throttle_s: 2.0
