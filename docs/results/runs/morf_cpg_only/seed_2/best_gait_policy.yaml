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
    - 2.359638827120548
    - -0.1721397539879142
    CF:
    - 0.6417475689587835
    - -0.08594014582900415
    FT:
    - 1.3062190323917835
    - 0.6155649788095194
provenance:
  seed: 2
  iteration: 150
  return: 0.5585419570034209
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
