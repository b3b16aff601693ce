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
    - 2.6559123524361774
    - -0.009037864216650177
    CF:
    - 0.5846973451387242
    - -0.05510599199245313
    FT:
    - -1.0830436191966606
    - 0.5153150917551992
provenance:
  seed: 4
  iteration: 140
  return: 0.6196565806816763
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
