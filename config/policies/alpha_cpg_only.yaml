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
weights:
  all:
    TC:
    - 2.4329164448719784
    - -0.3750213596255591
    CF:
    - 0.7991113561752887
    - -0.6069205359310536
    FT:
    - 1.2885470235348049
    - 1.2371235585125802
provenance:
  seed: 3
  iteration: 100
  return: 0.8333091180051144
  experiment: alpha_cpg_only
  note: best of 3 repeats by final evaluation (4 episodes, mean velocity 0.118 m/s); cpg-rbf export-policies
