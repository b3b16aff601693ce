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
    - 3.053032004257051
    - -0.007751621213001287
    CF:
    - 0.37824254457150286
    - -0.06293843886677414
    FT:
    - 0.6906983217150688
    - 0.3602357032378067
provenance:
  seed: 5
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
