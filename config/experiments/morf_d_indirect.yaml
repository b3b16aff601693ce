name: morf_d_indirect
description: "VI-B-2: MORF-D (MORF with a broken middle leg), tripod; CPG-RBF network, indirect encoding, from a random start"
robot: morf_d
controller: cpg_rbf
encoding: indirect
initial_policy: random
iterations: 350
repeats: 5
seed: 1
pibb:
  rollouts: 8
  exploration_variance: 0.015   # a variance: the sampler draws with sd sqrt(0.015)
  decay: 0.995
  temperature: 10.0             # h = 1/lambda
  initial_variance_factor: 2.0  # initial policy noise: twice the exploration variance
episode:
  duration_s: 5.0
  settle_s: 0.25
  reward:
    distance_weight: 3.0        # w1
    instability_weight: 1.0     # w2
    collision_exponent: 20.0    # w3
    slippage_weight: 1.0        # w4
    instability_threshold: 1.5
    collision_threshold: 1.0
    slip_speed_threshold_m_s: 0.025
    # Not in eq. (5): the fraction of ticks the body touches the ground, weighted 2 for
    # every robot. Without it PI^BB learns to throw the body forward onto its belly
    # (see README, "Reward").
    body_contact_weight: 2.0
