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
    - 2.900725786789094
    - -0.06358401870433592
    CF:
    - 0.9049248491186022
    - -0.11643098040858435
    FT:
    - -0.5993464519816428
    - 0.22816850464219746
provenance:
  seed: 4
  iteration: 151
  return: 0.792769750627856
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
