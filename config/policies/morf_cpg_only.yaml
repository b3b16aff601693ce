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
    - 2.4095153583076234
    - -0.07297164306982826
    CF:
    - 0.7127819284822272
    - -0.0021655133015885536
    FT:
    - 0.3036878567250049
    - 0.4522723824304649
provenance:
  seed: 3
  iteration: 110
  return: 0.5570886999785952
  experiment: morf_cpg_only
  note: best real-gait policy of 5 repeats (iteration 110; real gait on 100 % of 4 fresh episodes, 24 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.067 m/s); cpg-rbf export-policies
