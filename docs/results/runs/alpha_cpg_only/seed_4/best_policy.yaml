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
    - 2.8633847021250918
    - 0.008911366618091346
    CF:
    - 0.715877899482358
    - -0.10482774836632663
    FT:
    - -0.22259707583010757
    - 0.3971212869996583
provenance:
  seed: 4
  iteration: 118
  return: -0.04766324298430882
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
