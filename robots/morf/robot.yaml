# MORF, compact hexapod configuration (paper section VI-A-3). Joint names match
# robots/morf/hardware.yaml (Dynamixel IDs 11..63). Numbers: see the comment in morf.urdf.
# Joint ranges: the real robot's joint limiter, declared once, as morf.urdf's <limit>s
# (straight-leg FT convention: the authors' FT -80..0 deg is -170..-90 deg here; the URDF's
# header says why), read by the simulation, the controller's clamp and both bridges.
name: morf
urdf: morf.urdf
base_link: base_link
joint_roles: [TC, CF, FT]
# Left TC is mirrored: a positive TC turns a right leg forward and a left leg backward.
left_mirror_signs: [-1.0, 1.0, 1.0]
gait: tripod
# Initial static pose (rad, URDF joint angles): front legs 20 deg forward, hind 20 deg back,
# femur 30 deg up, tibia 120 deg below the femur, i.e. vertical; soles 0.0924 m below the body
# centre. Every joint sits well inside MORF's real ranges (the URDF's limits: TC front 42 deg
# back and 90 forward of it, middle +-22 deg, CF 35 deg down and 100 up, FT 30 deg towards
# straight and 50 folding), so a gait can move each joint both ways.
legs:
  - {name: L1, side: left, position: front, joints: [l1_tc, l1_cf, l1_ft], foot_link: l1_foot, initial_rad: [-0.349066, 0.523599, -2.094395]}
  - {name: L2, side: left, position: middle, joints: [l2_tc, l2_cf, l2_ft], foot_link: l2_foot, initial_rad: [0.0, 0.523599, -2.094395]}
  - {name: L3, side: left, position: hind, joints: [l3_tc, l3_cf, l3_ft], foot_link: l3_foot, initial_rad: [0.349066, 0.523599, -2.094395]}
  - {name: R1, side: right, position: front, joints: [r1_tc, r1_cf, r1_ft], foot_link: r1_foot, initial_rad: [0.349066, 0.523599, -2.094395]}
  - {name: R2, side: right, position: middle, joints: [r2_tc, r2_cf, r2_ft], foot_link: r2_foot, initial_rad: [0.0, 0.523599, -2.094395]}
  - {name: R3, side: right, position: hind, joints: [r3_tc, r3_cf, r3_ft], foot_link: r3_foot, initial_rad: [-0.349066, 0.523599, -2.094395]}
# Dynamixel XM430-W350 class: 4.1 N m stall, 4.8 rad/s no load (also the URDF effort and
# velocity). The joint target is rate-limited to 1.8 rad/s, the cap of the authors'
# simulation: servos without a speed limit let a learner launch the 3.6-kg body with
# bang-bang joints (seen in early training runs). Gains: a position servo that tracks the
# reference gait within a few degrees in simulation.
servo:
  stiffness_nm_per_rad: 20.0
  damping_nm_s_per_rad: 0.3
  torque_limit_nm: 4.1
  no_load_speed_rad_s: 4.8
  speed_limit_rad_s: 1.8
# Legs closer than this (m) get the full collision penalty of eq. (5).
collision_max_dist_m: 0.02
# Physics steps per 60-Hz control tick that a simulator should use: dt 1/60 s walks the reference tripod within 3 % of dt 1/240 s (README benchmark).
physics_substeps: 1
# Projected Gauss-Seidel sweeps per step (contacts, friction and servos solved together):
# with rapier's 2 the hexapods' joint power, and so their cost of transport, came out 19-34 %
# above its converged value (distance within 4-12 %); 8 sweeps bring it within 3-7 % of the
# dt-1/480-s, 16-sweep result for ~5 % more time per step (legged_sim BENCHMARK.md).
physics_pgs_iterations: 8
