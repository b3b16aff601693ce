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
weights:
  all:
    hip:
    - -1.445433791857146
    - -0.4503470380074188
    thigh:
    - 1.7929133376960256
    - 0.8590433235939868
    calf:
    - 3.1681661312794893
    - -0.6682261518361194
provenance:
  seed: 2
  iteration: 350
  return: 2.639405891808159
  experiment: laikago_cpg_only
  note: best of 5 repeats by final evaluation (4 episodes, mean velocity 0.274 m/s); cpg-rbf export-policies
