# Parameters of the policy_manager node (nodes/ros_nodes/policy_manager). Every value here is also the
# node's built-in default, so the node started bare behaves the same.
#   cargo run --bin policy_manager -- --ros-args --params-file config/policy_manager.yaml
policy_manager:
  ros__parameters:
    # Robot folder under robots/: the legs and joints faults and policies refer to.
    robot: morf
    # Policy library: one policy per *.yaml, named by its file stem. Empty: the environment
    # variable CPG_RBF_POLICY_DIR, else config/policies of the workspace. Re-read every
    # rescan_s seconds and on every request (training adds files while the node runs).
    policy_dir: ""
    rescan_s: 2.0
    # Active at start. Empty: the fault_policies entry for `none`.
    initial_policy: ""
    # Policy per set of broken legs ("<legs>=<policy>", legs `none` or comma-separated leg
    # names). A set not listed keeps the running policy. MORF-D is MORF with R2 broken; a
    # broken L2 needs a policy trained for that damage (robots/morf_d broken_legs: L2).
    fault_policies: ["none=morf_indirect", "R2=morf_d_semi_indirect"]
    # Automatic detection from joint_states vs the commands on joint_trajectory, judged per
    # joint over a sliding window of time_s seconds: a mean |measured - commanded| above
    # tolerance_rad, or a joint commanded to sweep >= 0.1 rad that moves less than
    # follow_ratio of it while a mean 0.2 of the sweep away from it, makes its leg faulty. A window, not a per-sample rule, because
    # healthy MORF middle legs lag their targets by up to 1.1 rad for half a second at a
    # time in rapier (over 2 s: mean error <= 0.62 rad, moving >= 0.59 of the command; a
    # broken R2: 1.65 rad, 0.01). Commands older than stale_s are not compared. Tracking
    # faults are cleared by the service or topic only.
    tracking:
      enabled: true
      tolerance_rad: 0.8
      time_s: 2.0
      follow_ratio: 0.25
      stale_s: 0.5
      # Compare only while a bridge says on diagnostics that it follows commands
      # (follows_commands=true; sim_bridge always, hardware_bridge once standing with torque on).
      needs_bridge_report: true
    # Servo errors from the hardware bridge on `diagnostics`: a DiagnosticStatus of level
    # ERROR with a value key "leg" (leg name) or "joint" (URDF joint name) breaks that leg;
    # level OK clears it again if recover_on_ok.
    diagnostics:
      enabled: true
      recover_on_ok: true
    # Restarts (SIGKILL included) while the suite runs: the active policy and the broken
    # legs are saved to state_file after every change (empty: $ROS_HOME/cpg_rbf/
    # <node>_domain<id>.state.json, ROS_HOME defaulting to ~/.ros; none: no file). At start
    # the node listens recovery.wait_s seconds before it publishes a policy: for the
    # bridges' latched leg_faults (servo faults, taken whatever the file says) and for the
    # controller's state; the saved state is resumed only if the controller runs the saved
    # policy (a restart), not after a fresh launch of the suite.
    state_file: ""
    recovery:
      wait_s: 1.5
      controller_state_topic: /cpg_rbf_controller/state
    use_sim_time: false
