//! The ROS 2 side shared by sim_bridge and hardware_bridge: topics, services, command checks and diagnostics over a robot backend trait
