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
    - 2.764023460557932
    - -0.06189588678566704
    CF:
    - 1.0302965857669975
    - -0.13384014642029363
    FT:
    - -0.651965769763351
    - 0.17978594925856956
provenance:
  seed: 1
  iteration: 260
  return: -0.22213930438592566
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
