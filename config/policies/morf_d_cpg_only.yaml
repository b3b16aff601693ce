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
    - 0.0006266145225269845
    - -0.7781171489855472
    CF:
    - -0.09394302929455045
    - 0.6583975171925707
    FT:
    - 0.09541804144000242
    - -0.431289616922065
provenance:
  seed: 4
  iteration: 350
  return: 0.209740491900415
  experiment: morf_d_cpg_only
  note: best of 5 repeats by final evaluation (4 episodes, mean velocity 0.018 m/s); cpg-rbf export-policies
