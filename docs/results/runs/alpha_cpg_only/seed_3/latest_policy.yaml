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
    - 2.4146667199915157
    - -0.10307852553946398
    CF:
    - 0.8988126318550723
    - -0.1384033499194342
    FT:
    - 0.0935736723811104
    - 0.29586482824706467
provenance:
  seed: 3
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
