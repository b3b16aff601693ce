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
    - 2.2550452124257085
    - -0.10403797805558021
    CF:
    - 1.0376388790872637
    - -0.11724352581668254
    FT:
    - 1.401750444037293
    - 0.6155944746555272
provenance:
  seed: 3
  iteration: 350
  experiment: morf_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
