# hardware_bridge: MORF's Dynamixel servos behind the bridge interface (same topics and
# services as sim_bridge). Every value here is the node's default; all are read-only. The
# servos themselves (port, baud, IDs, calibration, limits, rate, watchdog) are configured
# in hardware_config. See nodes/ros_nodes/hardware_bridge/README.md.
#   hardware_bridge --ros-args --params-file config/hardware_bridge.yaml -p port:=/dev/ttyUSB0
hardware_bridge:
  ros__parameters:
    # robots/<robot>: joint names, legs and the initial pose the robot stands up to
    robot: morf
    # servo configuration; relative paths: from the working directory, then beside robots/
    hardware_config: robots/morf/hardware.yaml
    # serial port overriding the file's (empty = the file's, /dev/ttyUSB0)
    port: ""
    # stand at the initial pose until the controller's first command (the watchdog, hold
    # after 200 ms and torque off after 2 s without commands, applies from then on)
    hold_until_first_command: true
    # pose (rad, TC CF FT) a leg broken by ~/set_leg_broken is held at: MORF-D's
    broken_pose_rad: [0.0, 1.570796, -1.745329]
    # joint_trajectory commands older than this vs the node's clock are dropped (0 = no check)
    command_max_age_s: 0.5
    # ... and stamped ahead of the node's clock by more than this (0 = no check; a sender stamping
    # with the system clock while the bridge runs on simulated time needs 0)
    command_max_future_s: 0.5
    # diagnostics (per-servo status, leg faults) period; leg faults are also published at once
    diagnostics_period_s: 1.0
    drop_warning_period_s: 1.0
