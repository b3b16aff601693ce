# Parameters of the cpg_rbf_controller node (nodes/ros_nodes/cpg_rbf_controller). Every value here is
# also the node's built-in default, so the node started bare behaves the same.
#   cargo run --bin cpg_rbf_controller -- --ros-args --params-file config/cpg_rbf_controller.yaml
#   ros2 param set /cpg_rbf_controller phi_scale 1.5      (live: phi_rad, phi_scale, blend_s)
cpg_rbf_controller:
  ros__parameters:
    # Robot folder under robots/: joint names (URDF), limits, servo speed limits, initial pose.
    robot: morf
    # Control rate, Hz: one CPG update and one joint_trajectory point per tick. Policies
    # trained at another rate are refused.
    rate_hz: 60.0
    # Policy run from the first tick. Empty: stand in the initial pose (CPG running) until
    # policy_manager publishes one on active_policy (latched), e.g.
    # config/policies/morf_indirect.yaml.
    policy_file: ""
    # Cross-fade from the old to the new policy's joint targets after a swap, s (the first
    # policy after standing starts at once, as in training). Whatever its value, no joint
    # moves faster than its servo speed limit (robot.yaml).
    blend_s: 1.0
    # CPG phi, rad per update (0 = the active policy's own network.phi_rad), times phi_scale.
    phi_rad: 0.0
    phi_scale: 1.0
    use_sim_time: false
