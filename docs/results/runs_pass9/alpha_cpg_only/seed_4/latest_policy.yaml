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
    - 2.7073261842831573
    - 0.042691042781947054
    CF:
    - 0.6859163777266999
    - -0.17490082780808627
    FT:
    - -0.07199699479775848
    - 0.5284232754417079
provenance:
  seed: 4
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
