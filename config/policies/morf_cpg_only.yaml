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
    - 1.4890060358005994
    - -0.0707697577833904
    CF:
    - 1.9625391963320618
    - -0.12811651163180485
    FT:
    - 0.11245799151812869
    - 0.8562992376282703
provenance:
  seed: 3
  iteration: 350
  return: 0.7333381502233931
  experiment: morf_cpg_only
  note: best of 5 repeats by final evaluation (4 episodes, mean velocity 0.080 m/s); cpg-rbf export-policies
