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
  output:
    map: tanh
    max_excursion_rad: 1.0
weights:
  all:
    TC:
    - 3.6498398958038494
    - -0.24086629004407167
    CF:
    - 0.8938457886143322
    - 0.0049317270077575085
    FT:
    - 1.3104906227233513
    - 0.545118978028912
provenance:
  seed: 5
  iteration: 350
  experiment: morf_d_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
