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
    - 1.591122199709273
    - -0.5431887919434855
    thigh:
    - -2.261747123020315
    - 0.01613988526341209
    calf:
    - 1.5918565156316238
    - -1.042893961769222
provenance:
  seed: 2
  iteration: 335
  return: -0.06892199348026457
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
