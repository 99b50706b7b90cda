# Defaults of the simulator node (mirrors msl_sim.config.SimConfig).
# Use: msl-sim --ros-args --params-file this.yaml
msl_sim:
  ros__parameters:
    scenario: default_mission     # shipped scenario name or path to a YAML file
    seed: -1                      # -1: the scenario's seed
    mode: lockstep                # lockstep | realtime
    perfect_localization: false   # publish /<robot>/pose and map -> <robot>/odom from ground truth
    lockstep_timeout: -1.0        # wall s to wait for cmd_vel; -1: scenario mission.lockstep_timeout
    lost_after: -1                # silent ticks before a robot is lost; -1: scenario mission.lost_after
    start_timeout: 10.0           # wall s to wait for every robot's cmd_vel publisher
    wait_subscribers: 0           # also wait until every per-robot topic and /clock have this many readers (/tf: never waited for)
    wait_reporters: 0             # also wait for this many /sources/reported publishers (msl-mission: one per search process)
    wait_deciders: 0              # also wait for this many /sources/confirmed and /sources/rejected publishers (msl-mission: 1)
    realtime_factor: 1.0          # realtime mode: sim seconds per wall second
    output_dir: ''                # report.json directory; '' = ./msl_runs/<scenario>-<stamp>
    write_report: true
    exit_on_finish: true          # shut down when the mission ends
    max_ticks: 0                  # 0 = no limit beyond mission.max_time
    status_every: 10              # publish /mission/status every N ticks
    sensor_qos: best_effort       # cmd_vel / pose subscriptions: best_effort (accepts both) | reliable
    publish_tf: true              # publish <robot>/odom -> <robot>/base_link on /tf
