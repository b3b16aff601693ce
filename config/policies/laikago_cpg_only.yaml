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
    - -0.8208017808404413
    - -0.20233447960642606
    thigh:
    - 1.8304551675599097
    - 0.3376614772562242
    calf:
    - 1.1962169566543446
    - -0.3245642427101097
provenance:
  seed: 1
  iteration: 275
  return: 2.260430820349683
  experiment: laikago_cpg_only
  note: best real-gait policy of 5 repeats (iteration 275; real gait on 100 % of 4 fresh episodes, 22 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.213 m/s); cpg-rbf export-policies
