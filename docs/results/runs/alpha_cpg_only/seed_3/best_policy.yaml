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
    - 2.7791989438423155
    - -0.03026430196806259
    CF:
    - 0.6624043781799049
    - -0.0856349244092352
    FT:
    - -0.250678434428343
    - 0.35119645985705183
provenance:
  seed: 3
  iteration: 129
  return: -0.0752030823797746
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
