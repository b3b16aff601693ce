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
    - -0.44993715570717957
    - -0.26385592074228714
    thigh:
    - 1.4654710823955615
    - 0.164742829680307
    calf:
    - 1.181722614195588
    - -0.02515618646403424
provenance:
  seed: 5
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
