# Defaults of the localization node (mirrors msl_localization.node_config.LocalizationConfig).
# Use: localization-node --ros-args --params-file this.yaml
localization:
  ros__parameters:
    robots: [agent_0, agent_1, mdp_agent]   # robots to localize, one filter each
    variant: tempered_augmented   # standard | double | triple | preprocessed_triple | kld | tempered_augmented
    n_particles: 1000             # budget (kld: maximum; preprocessed_triple: shared by 4 batches)
    resampler: multinomial        # multinomial (roulette wheel) | systematic | stratified | residual
    roughening_k: 0.2             # Gordon et al. roughening constant K (0 = off)
    zero_motion_updates: -1       # extra cycles on the first reading; -1 = variant default (5 / 0)
    # motion model
    trans_frac: 0.1               # translation std per metre moved
    rot_frac: 0.05                # rotation std per radian turned
    rot_per_m: 0.05               # rotation std (rad) per metre moved
    speed_std: 1.0                # m/s of unmodelled velocity (tide current)
    yaw_rate_std: 0.3             # rad/s of unmodelled yaw rate
    # measurement model
    min_outlier_prob: 0.02        # floor on the reading's outlier probability
    std_scale: 1.0                # multiplies the reading's std
    min_std: 0.05                 # m, floor on the std
    outlier_range: 0.0            # m, uniform outlier width; 0 = the reading's max_range
    # kld (AMCL-style)
    kld_epsilon: 0.05
    kld_z: 0.99
    kld_min_particles: 0          # 0 = max(50, n_particles // 10)
    alpha_slow: -1.0              # Augmented MCL; -1 = variant default (kld 0.001, others off)
    alpha_fast: -1.0              # -1 = variant default (kld 0.1)
    # node behaviour
    initial_cov_xy: 0.25          # m², for an initialpose with an all-zero covariance
    initial_cov_yaw: 0.07         # rad²
    particles_every: 1            # publish /<robot>/particles every k updates; 0 = never
    particles_max: 200            # at most this many poses per PoseArray
    odom_wait: 0.05               # wall s a reading waits for the odometry of its tick
    seed: 0                       # robot i's filter uses Generator(SeedSequence([seed, i]))
    warn_period: 2.0              # s between repeated warnings of one kind
    sensor_qos: best_effort       # odom / beacons subscriptions: best_effort (accepts both) | reliable
    tf_broadcast: true            # publish map -> <robot>/odom on /tf (AMCL's convention)
    transform_tolerance: 0.0      # s, future-date map -> odom by this much (AMCL)
    # start gate (msl-mission sets these in lockstep): subscriptions /<robot>/pose must have
    # matched before the first pose goes out; one count for all robots or one per robot
    wait_pose_readers: [0]        # 0 = no wait
    match_timeout: 15.0           # wall s the first pose waits for them at most
