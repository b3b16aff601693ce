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
    - 2.953245635507618
    - -0.04443513278851636
    CF:
    - 0.7934270075374066
    - -0.10854493326787493
    FT:
    - -0.46215414124613485
    - 0.38170567200324346
provenance:
  seed: 4
  iteration: 140
  return: -0.09229525769660336
  experiment: alpha_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
