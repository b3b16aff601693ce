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
    - -0.4262714244700771
    - -0.25049131333706637
    thigh:
    - 2.1350140019698025
    - -0.479075111360216
    calf:
    - 0.8212518843330404
    - -0.7431191627933429
provenance:
  seed: 5
  iteration: 346
  return: -0.05645697499473169
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
