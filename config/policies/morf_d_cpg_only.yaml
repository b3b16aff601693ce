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
    - 0.45523686705484445
    - -0.5516044417210882
    CF:
    - 0.021447121420865585
    - 0.0053590731235565355
    FT:
    - -0.18830890479222145
    - -0.029111604522140455
provenance:
  seed: 4
  iteration: 350
  return: 0.06819657790785447
  experiment: morf_d_cpg_only
  note: 'NO REAL GAIT: no repeat of 5 found one; the last policy with the best final return (4 episodes, mean velocity 0.010 m/s); cpg-rbf export-policies'
