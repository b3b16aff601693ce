version: 1
robot: morf_d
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
    - 3.8131992199105564
    - -0.4041606796560995
    CF:
    - 1.7149228593824226
    - 0.16086741380697406
    FT:
    - 0.8269480528868851
    - 0.6764056188394345
provenance:
  seed: 3
  iteration: 350
  return: -4.433167320135758
  experiment: morf_d_cpg_only
  note: 'NO REAL GAIT: no repeat of 5 found one; the last policy with the best final return (4 episodes, mean velocity 0.052 m/s); cpg-rbf export-policies'
