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
    - 2.548771271267485
    - -0.013279068512994749
    CF:
    - 0.6169135801709383
    - -0.06509125187601192
    FT:
    - -0.18653574748983098
    - 0.08199719606459957
provenance:
  seed: 2
  iteration: 180
  return: 0.7115489141182407
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
