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
    - -0.4464332281890956
    - -0.22157806583782447
    thigh:
    - 1.8462323956059625
    - -0.3540619125545492
    calf:
    - 1.9231922296271193
    - -0.8902161147363069
provenance:
  seed: 3
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
