# Defaults of the scripted driver node (mirrors msl_agents.scripted_driver.DriverConfig).
# Use: scripted-driver --ros-args --params-file this.yaml
scripted_driver:
  ros__parameters:
    robots:
    - ''
    pattern: lawnmower
    waypoints:
    - 0.0
    - 0.0
    spacing: 1.5
    team_index: -1
    team_size: 0
    speed: 0.5
    max_yaw_rate: 1.0
    tolerance: 0.3
    loop: true
    report_sources: false
    report_threshold: 0.4
    report_separation: 2.0
    report_id_base: 0
    sensor_qos: best_effort
