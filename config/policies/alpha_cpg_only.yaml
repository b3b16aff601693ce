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
    - 2.5261873062509506
    - -0.07296867921427776
    CF:
    - 0.7306732017583946
    - -0.09934071716162363
    FT:
    - 0.1059407362246021
    - 0.3751827544710171
provenance:
  seed: 3
  iteration: 350
  return: -0.3044230793603562
  experiment: alpha_cpg_only
  note: best real-gait policy of 5 repeats (iteration 350; real gait on 100 % of 4 fresh episodes, 24 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.100 m/s); cpg-rbf export-policies
