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
    - -0.4322293468842409
    - -0.2860786131597776
    thigh:
    - 1.4347510734915414
    - 0.1588525444375861
    calf:
    - 1.142829135782296
    - -0.05051428868216987
provenance:
  seed: 2
  iteration: 270
  return: 1.961690901933311
  experiment: laikago_cpg_only
  note: best real-gait policy of 5 repeats (iteration 270; real gait on 100 % of 4 fresh episodes, 17 of 24 under physics variations, 4 of 4 in MuJoCo, mean velocity 0.196 m/s); cpg-rbf export-policies
