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
    - -0.8226577579452212
    - -0.13322794285665976
    thigh:
    - 3.6317647183318322
    - 0.7226921653419254
    calf:
    - 1.850939207420835
    - -0.7585257202479544
provenance:
  seed: 1
  iteration: 308
  return: 2.525477208283087
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
