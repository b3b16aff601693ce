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
    - -0.9592470117916103
    - -0.357725877356064
    thigh:
    - 3.6515411484258053
    - 0.4070817954212502
    calf:
    - 0.18372827242334233
    - -0.7534593199042049
provenance:
  seed: 4
  iteration: 260
  return: 1.4906488687849857
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
