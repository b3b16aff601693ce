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
  return: -0.3515409104215846
  experiment: alpha_cpg_only
  note: best real-gait policy of 5 repeats (iteration 350; real gait on 100 % of 4 fresh episodes, 24 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.092 m/s); cpg-rbf export-policies
