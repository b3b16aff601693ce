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
    - -1.2522035924407806
    - -0.22059972174499326
    thigh:
    - 3.4006987443958367
    - 0.5414419883024438
    calf:
    - 1.6215182337852563
    - -0.5482097601465963
provenance:
  seed: 3
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
