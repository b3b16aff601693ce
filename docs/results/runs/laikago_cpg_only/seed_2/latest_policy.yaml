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
    - 0.04670968122357297
    - -0.2190568037716462
    thigh:
    - -0.1720782213103975
    - -0.33037853524317007
    calf:
    - 0.8541028148707883
    - -0.7068031188287561
provenance:
  seed: 2
  iteration: 350
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
