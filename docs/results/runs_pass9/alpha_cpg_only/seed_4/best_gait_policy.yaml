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
    - 2.46369532263384
    - 0.038640327825007134
    CF:
    - 0.8036389640354497
    - -0.03322550174603248
    FT:
    - -0.37880241353883864
    - 0.3140405664114595
provenance:
  seed: 4
  iteration: 140
  return: 0.6483891433390719
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
