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
    - 2.442725467812699
    - -0.04036373969140096
    CF:
    - 0.8928358454341542
    - -0.11818734032007823
    FT:
    - -0.2755644076868606
    - 0.26747190722027253
provenance:
  seed: 1
  iteration: 260
  return: 0.5757224826879769
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
