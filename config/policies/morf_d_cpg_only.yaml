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
    - -0.2408180059022538
    - -0.6277266271745715
    CF:
    - -0.13465442979524944
    - -0.07115143551437908
    FT:
    - 0.5488482565648993
    - 0.4807644686397797
provenance:
  seed: 1
  iteration: 350
  return: 0.03370001178040122
  experiment: morf_d_cpg_only
  note: 'NO REAL GAIT: no repeat of 1 found one; the last policy with the best final return (4 episodes, mean velocity 0.014 m/s); cpg-rbf export-policies'
