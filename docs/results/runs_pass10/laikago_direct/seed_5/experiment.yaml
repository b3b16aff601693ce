name: laikago_direct
description: 'VI-B-1: Laikago (quadruped, regular), trot; CPG-RBF network, direct encoding, from a random start'
robot: laikago
controller: cpg_rbf
encoding: direct
iterations: 350
repeats: 5
seed: 1
initial_policy: random
pibb:
  rollouts: 8
  exploration_variance: 0.015
  decay: 0.995
  temperature: 10.0
  initial_variance_factor: 2.0
network:
  alpha: 1.01
  phi_rad: 0.031415926535897934
  rate_hz: 60.0
  rbf_kernels: 20
  rbf_variance: 0.04
  output:
    map: tanh
    max_excursion_rad: 1.0
episode:
  duration_s: 5.0
  settle_s: 0.25
  flip_tilt_rad: 1.3089969389957472
  reward:
    distance_weight: 3.0
    instability_weight: 1.0
    collision_exponent: 20.0
    slippage_weight: 1.0
    body_contact_weight: 2.0
    limit_weight: 10.0
    attitude_weight: 2.0
    rate_limit_weight: 2.0
    height_sd_weight: 20.0
    gait_weight: 5.0
    instability_threshold: 1.5
    collision_threshold: 1.0
    collision_max_dist_m: 0.02
    slip_speed_threshold_m_s: 0.025
    gravity_m_s2: 9.82
  keep_collision_max_dist: false
  gait_criteria:
    min_body_off_ground: 0.95
    max_tilt_p95_rad: 0.25
    max_at_limit: 0.05
    max_rate_limited: 0.2
    duty_factor_range:
    - 0.35
    - 0.85
    pair_phase_offset: 0.5
    pair_phase_tolerance: 0.15
    min_speed_m_s: 0.05
    max_backslide_m: 0.05
    backslide_startup_s: 0.5
    max_legs_touching: 0.01
prerun:
  min_updates: 301
  max_updates: 600
evaluate_every: 5
evaluation_episodes: 3
history_every: 10
