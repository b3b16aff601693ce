# MORF-D: MORF with a broken middle leg (paper sections VI-B-2 and VI-B-3). A configuration of
# ../morf: same URDF, joints and servos; only the name and the broken leg differ.
extends: ../morf/robot.yaml
name: morf_d
# Which middle leg is broken is not published: a setting. Default R2 (right middle).
# Held pose (rad, inside MORF's real joint ranges): TC 0, femur straight up (CF 90 deg),
# tibia 100 deg below the femur (FT -100 deg), i.e. pointing outward
# 10 deg below horizontal: the sole is ~0.05 m above the CF axis, ~0.14 m above the ground
# when standing, so the leg cannot touch the ground unless the body rolls past ~40 deg.
broken_legs:
  R2: [0.0, 1.570796, -1.745329]
