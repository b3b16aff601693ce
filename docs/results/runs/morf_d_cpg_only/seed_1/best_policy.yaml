version: 1
robot: morf_d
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
    - 3.3057357295733403
    - -0.3601842850742947
    CF:
    - 1.106921701134748
    - 0.046094167882543245
    FT:
    - 1.082399734613593
    - 0.7329272085343254
provenance:
  seed: 1
  iteration: 207
  return: -4.092756052377451
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
