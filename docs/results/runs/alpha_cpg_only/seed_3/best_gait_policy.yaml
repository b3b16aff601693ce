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
    - 2.696529931396412
    - -0.09143954030505723
    CF:
    - 0.6269577417758927
    - -0.3562054438948494
    FT:
    - -0.13405581857653412
    - 0.5917426444059654
provenance:
  seed: 3
  iteration: 170
  return: -0.28909390296552356
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
