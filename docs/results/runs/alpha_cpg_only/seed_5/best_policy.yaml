version: 1
robot: alpha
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
    TC:
    - 2.850082882729082
    - -0.021941152285148362
    CF:
    - 0.35013547560652464
    - -0.05818574470391873
    FT:
    - 0.5225198729907977
    - 0.4548457802523389
provenance:
  seed: 5
  iteration: 289
  return: -0.1317289263020432
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
