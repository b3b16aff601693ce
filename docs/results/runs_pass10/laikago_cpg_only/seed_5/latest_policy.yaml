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
  output:
    map: tanh
    max_excursion_rad: 1.0
weights:
  all:
    hip:
    - -0.33768470337795004
    - -0.1944549557102466
    thigh:
    - 2.133586733636254
    - -0.46930518588023995
    calf:
    - 0.9164246718517921
    - -0.6963548311069055
provenance:
  seed: 5
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
