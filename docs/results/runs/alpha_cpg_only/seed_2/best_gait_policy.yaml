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
    - 2.805843858009291
    - -0.03370382275557199
    CF:
    - 0.5393781698248407
    - 0.022352832092354794
    FT:
    - 0.08746897939988792
    - 0.09013165001034247
provenance:
  seed: 2
  iteration: 180
  return: -0.21786994039082921
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
