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
    - -0.7787989145985439
    - -0.2411893734686475
    thigh:
    - 3.5208533537984126
    - 0.5180805977800025
    calf:
    - 1.5289751351676795
    - -0.5818974795572255
provenance:
  seed: 3
  iteration: 179
  return: 2.524200173115196
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
