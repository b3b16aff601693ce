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
    - 2.4626960675084986
    - -0.017512979630635542
    CF:
    - 0.4617869185303783
    - 0.06738363098681432
    FT:
    - 0.035237365175172466
    - 0.5258779806638624
provenance:
  seed: 5
  iteration: 55
  return: 0.6557367006700059
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
