version: 1
robot: morf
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
    - 2.532776309604835
    - -0.1436844976259159
    CF:
    - 0.7735562671351659
    - 0.008544841547187963
    FT:
    - 1.240992621996474
    - 0.5950046049680385
provenance:
  seed: 1
  iteration: 350
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
