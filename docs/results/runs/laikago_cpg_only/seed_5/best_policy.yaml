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
    - -0.9115706171949106
    - -0.2048640906327775
    thigh:
    - 1.7619329037216618
    - 0.2642719053243003
    calf:
    - 1.1499790883383476
    - -0.1346251816834101
provenance:
  seed: 5
  iteration: 261
  return: 2.3986338669954628
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
