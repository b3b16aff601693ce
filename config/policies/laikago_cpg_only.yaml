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
weights:
  all:
    hip:
    - 1.044379995960437
    - -0.24899072483271262
    thigh:
    - -0.486105994127454
    - 0.10456290728263316
    calf:
    - 0.9293298546159839
    - 0.05666940668889096
provenance:
  seed: 1
  iteration: 100
  return: -0.5534290826933833
  experiment: laikago_cpg_only
  note: best of 3 repeats by final evaluation (4 episodes, mean velocity -0.001 m/s); cpg-rbf export-policies
