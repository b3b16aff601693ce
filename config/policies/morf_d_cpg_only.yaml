version: 1
robot: morf_d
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
    - 0.24780069710693806
    - -0.5007560056065942
    CF:
    - 0.3423894581826157
    - -0.18049695541313776
    FT:
    - -0.33260299436103224
    - 0.23690009363261394
provenance:
  seed: 3
  iteration: 100
  return: 0.1089452828462144
  experiment: morf_d_cpg_only
  note: best of 3 repeats by final evaluation (4 episodes, mean velocity 0.014 m/s); cpg-rbf export-policies
