# MORF-D: MORF with a broken middle leg (paper sections VI-B-2 and VI-B-3). A configuration of
# ../morf: same URDF, joints and servos; only the name and the broken leg differ.
extends: ../morf/robot.yaml
name: morf_d
# Which middle leg is broken is not published: a setting. Default R2 (right middle).
# Held pose (rad): TC 0, femur 75 deg up, tibia 57 deg below the femur, i.e. 18 deg above
# horizontal pointing outward: the sole is ~0.10 m above the TC axis, ~0.2 m above the ground
# when standing, so the leg cannot touch the ground unless the body rolls past ~45 deg.
broken_legs:
  R2: [0.0, 1.308997, -1.0]
