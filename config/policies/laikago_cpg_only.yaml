version: 1
robot: laikago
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
    hip:
    - -0.6896029995723666
    - -0.27310425389103676
    thigh:
    - 1.9381200341899694
    - 0.34413512805791513
    calf:
    - 1.160422697093816
    - -0.3170629308909866
provenance:
  seed: 1
  iteration: 185
  return: 2.2803408088090853
  experiment: laikago_cpg_only
  note: best real-gait policy of 1 repeats (iteration 185; real gait on 75 % of 4 fresh episodes, mean velocity 0.214 m/s); cpg-rbf export-policies
