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
    - 3.5143207685660096
    - -0.45347836909608796
    CF:
    - 0.9815049641096989
    - -0.073136488038395
    FT:
    - 0.1880330497329244
    - 0.6880868080038992
provenance:
  seed: 4
  iteration: 226
  return: -4.04664808703766
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
