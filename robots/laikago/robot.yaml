# Unitree Laikago (paper section VI-A-2). Numbers: see the comment in laikago.urdf.
# Joint ranges: Unitree's published limits (hip -50..60, thigh -30..225, calf -159..-35 deg),
# declared once, as the URDF's <limit>s, which the simulation, the controller and any bridge
# read.
name: laikago
urdf: laikago.urdf
base_link: base_link
joint_roles: [hip, thigh, calf]
# Left hips mirrored: a positive hip moves a right foot inward (+y) and, mirrored, a left foot inward.
left_mirror_signs: [-1.0, 1.0, 1.0]
gait: trot
# Initial static pose: hip 0, thigh 0.67 rad, calf -1.3 rad (Unitree's standing pose):
# knee behind the hip, foot 8 mm behind the hip and 0.398 m below it.
legs:
  - {name: LF, side: left, position: front, joints: [lf_hip, lf_thigh, lf_calf], foot_link: lf_foot, initial_rad: [0.0, 0.67, -1.3]}
  - {name: RF, side: right, position: front, joints: [rf_hip, rf_thigh, rf_calf], foot_link: rf_foot, initial_rad: [0.0, 0.67, -1.3]}
  - {name: LH, side: left, position: hind, joints: [lh_hip, lh_thigh, lh_calf], foot_link: lh_foot, initial_rad: [0.0, 0.67, -1.3]}
  - {name: RH, side: right, position: hind, joints: [rh_hip, rh_thigh, rh_calf], foot_link: rh_foot, initial_rad: [0.0, 0.67, -1.3]}
# Torque and no-load speed per joint come from the URDF (18.954 / 40 N m, 27 / 12.794 rad/s).
# Chosen: stiff position gains (at 120 N m/rad the 25-kg trunk sank onto its hind legs in a
# trot and rolled over), and the target rate-limited to 4 rad/s (the motors' own 12.8-27 rad/s
# let a trot start with a jump of the targets).
servo:
  stiffness_nm_per_rad: 300.0
  damping_nm_s_per_rad: 8.0
  speed_limit_rad_s: 4.0
  # Reflected rotor inertia of the geared motors (chosen; the usual 0.01 kg m^2 of MuJoCo
  # models of Unitree legs): without it the stiff servos tipped the trot
  # over at dt 1/60 s (measured with 2 Gauss-Seidel sweeps).
  armature_kg_m2: 0.01
collision_max_dist_m: 0.05
# Physics per 60-Hz control tick that a simulator should use: one step (dt 1/60 s) with 16
# Gauss-Seidel sweeps (contacts, friction and the stiff servos are solved together; with
# the 2 the other robots use the trot walks 35 % short at 1/60 s). Over the reference trot and the shipped
# policies, 5 seeds each, this walks within a median 10 % of its distance at dt 1/480 s (the
# accuracy of 2 steps with 2 sweeps, and of MuJoCo at 1/240 s) at half their cost, and its
# mean power is within 3.5 % instead of 11 % (legged_sim BENCHMARK.md).
physics_substeps: 1
physics_pgs_iterations: 16
