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
    - 3.0135908747417504
    - -0.021088824634290262
    CF:
    - 0.8508830512795053
    - -0.17550108648465815
    FT:
    - -0.5592999930975766
    - 0.36031753032896385
provenance:
  seed: 4
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
