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
    - 1.8145938560913957
    - -1.014241964677744
    thigh:
    - -3.549458640607346
    - 0.012722048546609861
    calf:
    - 1.1183416691626902
    - -0.6839862044811987
provenance:
  seed: 2
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
