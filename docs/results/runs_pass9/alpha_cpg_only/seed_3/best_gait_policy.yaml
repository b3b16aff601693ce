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
    - 2.764603027936795
    - -0.04871780997629089
    CF:
    - 0.6268207223581233
    - -0.017648514934262217
    FT:
    - -0.17098039444281182
    - 0.20700195332886848
provenance:
  seed: 3
  iteration: 210
  return: 0.6238340797927407
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
