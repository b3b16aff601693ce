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
    - 2.4191701742797367
    - -0.02635571661884606
    CF:
    - 0.88837125874724
    - -0.12615443195796558
    FT:
    - 1.0941135653643268
    - 0.6409513121076001
provenance:
  seed: 1
  iteration: 335
  return: 0.5356868345701339
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
