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
    - 2.9463760108301047
    - -0.06748186510394656
    CF:
    - 0.6114929581319762
    - -0.10244929563753831
    FT:
    - 0.09647609838475263
    - 0.616252830832314
provenance:
  seed: 1
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
