# sim_bridge: the rapier simulation of a robot folder behind the bridge interface (same
# topics and services as hardware_bridge). Every value here is the node's default; all are
# read-only (set them here or with -p name:=value). See nodes/ros_nodes/sim_bridge/README.md.
#   sim_bridge --ros-args --params-file config/sim_bridge.yaml
sim_bridge:
  ros__parameters:
    # robots/<robot> (or a path to a robot folder)
    robot: morf
    # paced: one tick per control period on wall time (real-time factor 1);
    # lockstep: as fast as possible, tick n+1 once the command for tick n arrived
    # (cpg_rbf_controller with use_sim_time: true closes the loop on /clock)
    mode: paced
    # lockstep: tick anyway after this many wall seconds without a command
    lockstep_timeout_s: 0.5
    # pose (rad, TC CF FT) of a leg broken by ~/set_leg_broken: MORF-D's (robots/morf_d)
    broken_pose_rad: [0.0, 1.570796, -1.745329]
    physics:
      control_hz: 60.0
      # 0 = the robot folder's physics_substeps (MORF, Laikago: 1)
      substeps: 0
      solver_iterations: 1
      # 0 = the robot folder's physics_pgs_iterations (MORF: 2, Laikago: 16)
      pgs_iterations: 0
      ground_friction: 0.9
      gravity_m_s2: 9.81
      spawn_clearance_m: 0.002
    episode:
      # ~/run_episode: longest episode a request may ask for, s
      max_duration_s: 120.0
      # ~/run_episode: episodes run at the same time (one core each)
      workers: 1
    # joint_trajectory commands older than this vs the sim time are dropped (0 = no check)
    command_max_age_s: 0.5
    # ... and stamped ahead of the sim time by more than this (0 = no check; a sender stamping
    # with the system clock while the bridge runs on simulated time needs 0)
    command_max_future_s: 0.5
    diagnostics_period_s: 1.0
    drop_warning_period_s: 1.0
    imu_frame_id: base_link
    odom_frame_id: odom
    base_frame_id: base_link
