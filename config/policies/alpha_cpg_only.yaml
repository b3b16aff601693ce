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
    - 2.8817827543688432
    - -0.17350663911182587
    CF:
    - 1.8166680953682117
    - -0.7208307486148493
    FT:
    - 1.0053271302599058
    - 3.1102802550277504
provenance:
  seed: 3
  iteration: 350
  return: 1.0917200090442107
  experiment: alpha_cpg_only
  note: best of 5 repeats by final evaluation (4 episodes, mean velocity 0.158 m/s); cpg-rbf export-policies
