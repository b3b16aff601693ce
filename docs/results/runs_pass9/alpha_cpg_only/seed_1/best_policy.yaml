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
    - 2.4917068528006916
    - 0.031073634379668435
    CF:
    - 0.7489752518423219
    - -0.05504636736462315
    FT:
    - -0.05533500903440661
    - 0.3239565772957016
provenance:
  seed: 1
  iteration: 264
  return: 0.7355054452638387
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
