version: 1
robot: laikago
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
    hip:
    - -0.6687350679332392
    - -0.455475013575035
    thigh:
    - 1.6030339816402042
    - 0.25608998177235376
    calf:
    - 1.3774576420853974
    - -0.1488048838383637
provenance:
  seed: 1
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
