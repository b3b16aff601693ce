# A trained CPG-RBF (or CPG-only) locomotion policy: everything a controller needs to run it.
# Published latched (reliable, transient local, depth 1) by policy_manager on `active_policy`.
#   ros2 topic echo --qos-durability transient_local --qos-reliability reliable /active_policy

string CONTROLLER_CPG_RBF="cpg_rbf"
string CONTROLLER_CPG_ONLY="cpg_only"
string ENCODING_INDIRECT="indirect"
string ENCODING_SEMI_INDIRECT="semi_indirect"
string ENCODING_DIRECT="direct"

# Policy name, unique in the policy library (e.g. "morf_indirect").
string name
# Robot the policy was trained for (e.g. "morf", "morf_d", "laikago", "alpha").
string robot
# "cpg_rbf" (CPG reshaped by the RBF layer) or "cpg_only" (CPG outputs scaled and offset).
string controller
# Weight sharing: "indirect" (one set for all legs), "semi_indirect" (one set per
# contralateral leg pair), "direct" (one set per leg).
string encoding
# SO(2) CPG gain alpha (dimensionless, paper: 1.01).
float64 alpha
# SO(2) CPG rotation angle phi, in radians per update (paper: 0.01 pi).
float64 phi_rad
# CPG/controller update rate the policy was trained at, in Hz (paper: 60).
float64 rate_hz
# Number of RBF kernels H (paper: 20); kept but unused by "cpg_only".
uint32 rbf_kernels
# Common RBF variance sigma^2 (dimensionless, in CPG-output units squared; paper: 0.04).
float64 rbf_variance
# How motor-neuron outputs become joint targets: "clamp" (the paper: initial pose + output,
# clamped to the joint range; "" means the same) or "tanh" (squashed smoothly into the
# range within max_excursion_rad of the initial pose).
string output_map
# For "tanh": the largest offset from the initial pose a target can reach, in radians.
float64 max_excursion_rad
# Weight-group names in the order their weights appear in `weights`
# (e.g. ["all"], ["front", "middle", "hind"], ["L1", "L2", "L3", "R1", "R2", "R3"]).
string[] groups
# Joint roles within a leg, in weight order (e.g. ["TC", "CF", "FT"]).
string[] joint_roles
# Synaptic weights in radians of joint offset per unit RBF activation, group-major, then
# joint role, then kernel: weights[(g * len(joint_roles) + j) * rbf_kernels + h].
# For "cpg_only": 2 per (group, joint role): gain (rad per unit CPG output), offset_rad.
float64[] weights
# Provenance: PI^BB random seed of the training run.
uint64 seed
# Provenance: PI^BB iteration these weights come from.
uint32 iteration
# Provenance: return (paper eq. 5, dimensionless) of these weights when evaluated.
float64 return_value
