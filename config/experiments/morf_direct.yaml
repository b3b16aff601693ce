name: morf_direct
description: "VI-B-1: MORF (hexapod), tripod; CPG-RBF network, direct encoding, from a random start"
robot: morf
controller: cpg_rbf
encoding: direct
initial_policy: random
iterations: 350
repeats: 5
seed: 1
pibb:
  rollouts: 8
  # Not the paper's 0.015: the same exploration per policy as the indirect encoding,
  # 0.015 shared out over the 6 legs' own trajectories (0.015 / 6 per weight). At
  # 0.015 per weight no repeat found a real gait (pass 6: final returns about -11, the
  # hexapods' indirect -1.1 to 0.4): PI^BB gives most of the weight to the best one or two
  # of 8 rollouts (h = 10), so each update moved every weight by most of a noise draw,
  # over 360 independently perturbed weights mostly at random.
  exploration_variance: 0.0025  # a variance: the sampler draws with sd sqrt(0.0025)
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
    # Not in eq. (5) either, for real gaits (README, "What is learned"): the fraction of
    # joint-ticks with a target at a limit (weighted 10: 5 % costs as much as 0.17 m of
    # distance) and the body rocking, mean |roll| + |pitch| in rad (weighted 2). The paper's
    # instability sees only |mean roll| and |mean pitch|, zero for symmetric rocking.
    limit_weight: 10.0
    attitude_weight: 2.0
    # ... and for smooth gaits: the fraction of joint-ticks whose target the servo's speed
    # limit cut (weighted 2: speed-limited triangle waves are not targets the servo
    # follows), and the body bobbing, the standard deviation of its height in m (weighted
    # 20; the paper's var(z) in m^2 does not see an 8-cm bob).
    rate_limit_weight: 2.0
    height_sd_weight: 20.0
    # ... and the gait itself: the episode's shortfall from the "real gait" verdict, each
    # criterion's distance past its threshold as a share of it (at most 1), summed; 0 for a
    # real gait, weighted 5 (README, "Real gait"). Without it PI^BB traded the gait's parts
    # for distance: semi-indirect lifted the middle legs.
    gait_weight: 5.0
# The paper's network with one change: each motor neuron's output is squashed smoothly (tanh)
# into its joint's real range within 1 rad of the standing pose, so no weight can press a
# joint against its limit and small outputs pass unchanged. `output: {map: clamp}` is the
# paper's unbounded form (the target clamped to the joint range).
network:
  alpha: 1.01
  phi_rad: 0.031415926535897934   # 0.01 pi
  rate_hz: 60.0
  rbf_kernels: 20
  rbf_variance: 0.04
  output: {map: tanh, max_excursion_rad: 1.0}
# theta is evaluated every 5 iterations on 3 fresh episodes: its gait report, the verdict's
# learning curve and the best policy with the "real gait" verdict on all 3 (the one shipped).
evaluate_every: 5
evaluation_episodes: 3
