# Which legs are broken, and who said so. Published by policy_manager on `leg_faults`
# (reliable, transient local, depth 1); also accepted as input on the same topic type.
#   ros2 topic pub --once /leg_faults cpg_rbf_msgs/msg/LegFaults "{broken_legs: [L2], source: topic}"

string SOURCE_SERVICE="service"
string SOURCE_JOINT_TRACKING="joint_tracking"
string SOURCE_SERVO_ERROR="servo_error"
string SOURCE_TOPIC="topic"

std_msgs/Header header
# Names of the legs currently broken (robot config names, e.g. "L2", "R2"); empty = healthy.
string[] broken_legs
# What reported the latest change: "service" | "joint_tracking" | "servo_error" | "topic".
string source
