# State of the cpg_rbf_controller, published every tick (reliable, volatile, depth 10).
#   ros2 topic echo /controller_state

# Stamp of the tick (sim time when use_sim_time), frame_id empty.
std_msgs/Header header
# Name of the policy whose targets are being sent (the new one while blending).
string active_policy
# CPG phase atan2(o1, o0), in radians in (-pi, pi].
float64 phase_rad
# The two SO(2) CPG neuron outputs (o0, o1), dimensionless in (-1, 1).
float64[2] cpg_outputs
# Current CPG rotation angle phi, in radians per update.
float64 phi_rad
# Resulting CPG frequency phi * rate / (2 pi), in Hz.
float64 frequency_hz
# Controller ticks since start.
uint64 tick
# True while joint targets are being blended from the previous to the active policy.
bool blending
