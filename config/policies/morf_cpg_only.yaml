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
weights:
  all:
    TC:
    - 1.6411515223888926
    - 0.029032554603040786
    CF:
    - 1.3351645818510134
    - -0.2046764751076494
    FT:
    - 0.10859703749059349
    - 0.9188797316584267
provenance:
  seed: 3
  iteration: 100
  return: 0.6662602268525155
  experiment: morf_cpg_only
  note: best of 3 repeats by final evaluation (4 episodes, mean velocity 0.080 m/s); cpg-rbf export-policies
