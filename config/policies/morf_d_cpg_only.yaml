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
    - -0.1587925183712951
    - -0.6334663288148391
    CF:
    - -0.08695822818369442
    - 0.04844538067785766
    FT:
    - 0.15609177783080871
    - 0.20756805184378255
provenance:
  seed: 2
  iteration: 350
  return: 0.05573718377203391
  experiment: morf_d_cpg_only
  note: 'NO REAL GAIT: no repeat of 2 found one; the last policy with the best final return (4 episodes, mean velocity 0.012 m/s); cpg-rbf export-policies'
