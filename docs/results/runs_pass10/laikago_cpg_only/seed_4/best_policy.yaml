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
    - 1.0191600736348854
    - 0.07317856092693241
    thigh:
    - 0.891013519717195
    - 0.19375627273340632
    calf:
    - 0.9134919681423008
    - -0.0984658593956988
provenance:
  seed: 4
  iteration: 5
  return: -2.2045423568282363
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
