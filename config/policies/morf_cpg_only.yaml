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
    - 2.6722219906495925
    - -0.10356595278996074
    CF:
    - 0.7298256449309777
    - 0.09053149820488975
    FT:
    - -0.017038593657781046
    - 0.17011527074135288
provenance:
  seed: 2
  iteration: 65
  return: 0.45601164454965515
  experiment: morf_cpg_only
  note: best real-gait policy of 2 repeats (iteration 65; real gait on 75 % of 4 fresh episodes, mean velocity 0.052 m/s); cpg-rbf export-policies
