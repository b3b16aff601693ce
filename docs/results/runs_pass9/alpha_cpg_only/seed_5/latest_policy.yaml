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
    - 2.9439356829585432
    - 0.010930158958242106
    CF:
    - 0.6080026347228656
    - 0.03130533681221546
    FT:
    - -0.22877573645313654
    - 0.11543934678906237
provenance:
  seed: 5
  iteration: 350
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
