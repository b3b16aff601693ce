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
    - 2.377834420531435
    - -0.09308674730036634
    CF:
    - 0.6571816098680241
    - -0.007424172227834331
    FT:
    - 0.523303615385647
    - 0.681261340599253
provenance:
  seed: 1
  iteration: 350
  return: 0.28791521365753886
  experiment: morf_cpg_only
  note: best real-gait policy of 2 repeats (iteration 350; real gait on 100 % of 4 fresh episodes and 24 of 24 under physics variations, mean velocity 0.059 m/s); cpg-rbf export-policies
