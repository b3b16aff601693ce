# Alpha, the SDU dung-beetle hexapod (paper section VI-A-1): irregular, the front, middle and
# hind legs differ in length and range. Numbers (chosen, 1:22 dung beetle): see alpha.urdf.
# Joint ranges: the URDF's <limit>s, chosen so that no command inside them puts a leg into the
# body or into another leg (legged_sim's tests check every corner of each leg's range).
name: alpha
urdf: alpha.urdf
base_link: base_link
joint_roles: [TC, CF, FT]
left_mirror_signs: [-1.0, 1.0, 1.0]
gait: tripod
# Initial static pose: front legs 40 deg forward, hind 35 deg back; FT solved (robots/tools/
# make_urdf.py) so that every sole is 0.12 m below the thorax centre.
legs:
  - {name: L1, side: left, position: front, joints: [l1_tc, l1_cf, l1_ft], foot_link: l1_foot, initial_rad: [-0.698132, 0.087266, -1.249600]}
  - {name: L2, side: left, position: middle, joints: [l2_tc, l2_cf, l2_ft], foot_link: l2_foot, initial_rad: [0.0, 0.261799, -1.435900]}
  - {name: L3, side: left, position: hind, joints: [l3_tc, l3_cf, l3_ft], foot_link: l3_foot, initial_rad: [0.610865, 0.261799, -1.161000]}
  - {name: R1, side: right, position: front, joints: [r1_tc, r1_cf, r1_ft], foot_link: r1_foot, initial_rad: [0.698132, 0.087266, -1.249600]}
  - {name: R2, side: right, position: middle, joints: [r2_tc, r2_cf, r2_ft], foot_link: r2_foot, initial_rad: [0.0, 0.261799, -1.435900]}
  - {name: R3, side: right, position: hind, joints: [r3_tc, r3_cf, r3_ft], foot_link: r3_foot, initial_rad: [-0.610865, 0.261799, -1.161000]}
# Chosen: Dynamixel MX-64 class servos (6.0 N m stall, 6.6 rad/s no load, the URDF values),
# target rate-limited to 1.8 rad/s like MORF.
servo:
  stiffness_nm_per_rad: 40.0
  damping_nm_s_per_rad: 0.5
  speed_limit_rad_s: 1.8
# Legs closer than this (m) get the full collision penalty of eq. (5), as on MORF. Alpha's
# middle and hind coxae are mounted close (its crowded thorax): 0.029 m apart standing, about
# 0.020 m at their closest while walking, 0.0145 m with both TCs at their facing limits. At
# 0.03 the term was saturated at 1 in every pose, standing included, and told no two policies
# apart; at 0.02 standing costs (0.02/0.029)^20 = 6e-4 and the facing limits the full 1.
collision_max_dist_m: 0.02
# Physics steps per 60-Hz control tick that a simulator should use: dt 1/60 s walks the reference tripod within 5 % of dt 1/240 s (README benchmark).
physics_substeps: 1
# Projected Gauss-Seidel sweeps per step (contacts, friction and servos solved together):
# with rapier's 2 the hexapods' joint power, and so their cost of transport, came out 19-34 %
# above its converged value (distance within 4-12 %); 8 sweeps bring it within 3-7 % of the
# dt-1/480-s, 16-sweep result for ~5 % more time per step (legged_sim BENCHMARK.md).
physics_pgs_iterations: 8
