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
  output:
    map: tanh
    max_excursion_rad: 1.0
weights:
  all:
    TC:
    - 1.9990728482346252
    - -0.1210424368965197
    CF:
    - 0.3132224128595745
    - 0.05541265427706633
    FT:
    - 0.9754453325510224
    - 0.5083321035591112
provenance:
  seed: 2
  iteration: 350
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
