version: 1
robot: alpha
controller: cpg_only
encoding: indirect
network:
  alpha: 1.01
  phi_rad: 0.031415926535897934
  rate_hz: 60.0
  rbf_kernels: 20
  rbf_variance: 0.04
  output:
    map: tanh
    max_excursion_rad: 1.0
weights:
  all:
    TC:
    - 2.908862689606923
    - -0.05893271600532361
    CF:
    - 0.6527594521374116
    - -0.11026960427155955
    FT:
    - -0.0008194977245587001
    - 0.28366008351406846
provenance:
  seed: 5
  iteration: 190
  return: 0.6741700406432394
  experiment: alpha_cpg_only
  note: best real-gait policy of 5 repeats (iteration 190; real gait on 100 % of 4 fresh episodes, 24 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.102 m/s); cpg-rbf export-policies
