version: 1
robot: laikago
controller: cpg_only
encoding: indirect
network:
  alpha: 1.01
  phi_rad: 0.031415926535897934
  rate_hz: 60.0
  rbf_kernels: 20
  rbf_variance: 0.04
weights:
  all:
    hip:
    - -1.069712356377172
    - -0.6701910336573782
    thigh:
    - 2.7923063138460873
    - 0.27922571889298486
    calf:
    - 1.9012978427439844
    - -0.07365299104700697
provenance:
  seed: 1
  iteration: 350
  return: 3.3309309987693454
  experiment: laikago_cpg_only
  note: best of 5 repeats by final evaluation (4 episodes, mean velocity 0.326 m/s); cpg-rbf export-policies
