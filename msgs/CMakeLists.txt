cmake_minimum_required(VERSION 3.8)
project(cpg_rbf_msgs)

# The Rust crate of the same name lives in this folder too (Cargo.toml, src/); colcon
# builds this package with ament_cmake and ignores the Rust sources.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Policy.msg"
  "msg/ControllerState.msg"
  "msg/LegFaults.msg"
  "msg/EpisodeWorkerStatus.msg"
  "srv/SwapPolicy.srv"
  "srv/ListPolicies.srv"
  "srv/SetLegFault.srv"
  "srv/SetLegBroken.srv"
  "srv/RunEpisode.srv"
  "action/Train.action"
  DEPENDENCIES builtin_interfaces std_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
