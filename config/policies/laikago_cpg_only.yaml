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
    - 1.5766847649642866
    - -0.7423223555200934
    thigh:
    - -3.089822578809543
    - 0.02599370465814906
    calf:
    - 1.2590078624842098
    - -0.8692986091720879
provenance:
  seed: 2
  iteration: 290
  return: 0.41424756246544375
  experiment: laikago_cpg_only
  note: best real-gait policy of 5 repeats (iteration 290; real gait on 100 % of 4 fresh episodes, 23 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.122 m/s); cpg-rbf export-policies
