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
    - -0.1322149759647438
    - -0.3926633581051493
    thigh:
    - 0.4980162345264242
    - -0.3408422824425125
    calf:
    - 1.045496579170624
    - -0.7718317219072235
provenance:
  seed: 1
  iteration: 60
  return: -5.459215286362159
  experiment: laikago_cpg_only
  note: cpg-rbf train 0.1.0 (PI^BB)
