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
    - 2.6857416974466526
    - 0.04663058415736519
    CF:
    - 0.6119873187593724
    - -0.06498191205980654
    FT:
    - -0.19214770926811717
    - 0.32411486893380825
provenance:
  seed: 2
  iteration: 103
  return: 0.8258014927512627
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
