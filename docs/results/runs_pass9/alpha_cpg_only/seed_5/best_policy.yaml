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
    - 2.979375183466684
    - -0.03456174823624301
    CF:
    - 0.5777040259841125
    - -0.10400994769145687
    FT:
    - -0.1362750145896105
    - 0.21972655094728874
provenance:
  seed: 5
  iteration: 346
  return: 0.8418033979672679
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
