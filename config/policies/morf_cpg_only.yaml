version: 1
robot: morf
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
    - 2.4745215305655974
    - -0.054650177403836306
    CF:
    - 0.8143205497209396
    - -0.07060049207307033
    FT:
    - 1.3045663956340363
    - 0.5905284885453956
provenance:
  seed: 5
  iteration: 190
  return: 0.5656499371023753
  experiment: morf_cpg_only
  note: best real-gait policy of 5 repeats (iteration 190; real gait on 100 % of 4 fresh episodes, 24 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.071 m/s); cpg-rbf export-policies
