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
    - 2.2766654468622654
    - -0.11708692738874492
    CF:
    - 0.867484331856495
    - -0.09996457192498848
    FT:
    - 1.1641003947847788
    - 0.6924811475459822
provenance:
  seed: 1
  iteration: 278
  return: 0.6510081992253439
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
