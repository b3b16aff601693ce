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
    - 4.014048252948348
    - -0.49701067499777657
    CF:
    - 1.2166419792006429
    - 0.12514480121811852
    FT:
    - 1.170268169921121
    - 0.6344341233991452
provenance:
  seed: 1
  iteration: 350
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
